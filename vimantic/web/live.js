// The live feed of one map: `WS /maps/{map}/events`, reconnecting with a growing pause when it drops.
// After every (re)connection the page reloads what it shows, since changes may have been missed meanwhile.

import { mapPath } from "./api.js";

export class LiveFeed {
  constructor({ onHello, onChange, onState, onError }) {
    this.handlers = { onHello, onChange, onState, onError };
    this.socket = null;
    this.mapId = null;
    this.retry = 500;
    this.timer = null;
  }

  open(mapId) {
    this.close();
    this.mapId = mapId;
    this.#connect();
  }

  close() {
    this.mapId = null;
    clearTimeout(this.timer);
    if (this.socket) {
      this.socket.onclose = null;
      this.socket.close();
      this.socket = null;
    }
    this.handlers.onState("offline");
  }

  #connect() {
    const mapId = this.mapId;
    const scheme = location.protocol === "https:" ? "wss:" : "ws:";
    const socket = new WebSocket(`${scheme}//${location.host}${mapPath(mapId, "/events")}`);
    this.socket = socket;
    let final = false;
    socket.onmessage = (event) => {
      let message;
      try {
        message = JSON.parse(event.data);
      } catch {
        return;
      }
      if (message.type === "hello") {
        this.retry = 500;
        this.handlers.onState("live");
        this.handlers.onHello(message);
      } else if (message.type === "change") {
        this.handlers.onChange(message);
      } else if (message.type === "error") {
        final = true; // unless the close code says to come back later (1013)
        this.handlers.onError(message.error);
      }
    };
    socket.onclose = (event) => {
      if (this.socket !== socket || this.mapId !== mapId) return;
      this.socket = null;
      if (event.code !== 1013 && (final || event.code === 4404 || event.code === 1008)) {
        this.handlers.onState("offline");
        return;
      }
      this.handlers.onState("reconnecting");
      this.timer = setTimeout(() => this.#connect(), this.retry);
      this.retry = Math.min(this.retry * 2, 10000);
    };
  }
}
