// The page: choose a map, show it, follow it live. Loading and live updates are here; drawing is in view.js,
// the side panel and dialogs in panels.js, reading the routes in sources.js.

import { setTokenPrompt } from "./api.js";
import { LiveFeed } from "./live.js";
import { DetailsPanel, RobotDialog, RoomTooltip, SettingsPanel, TaskBox, askToken } from "./panels.js";
import { readGrid, readMap, readMaps, readObjects, readRobots, readRooms, readSettings } from "./sources.js";
import { MapView } from "./view.js";

const $ = (selector) => document.querySelector(selector);
// A new layout, a new map, or a map written directly (SPARQL update, graph store, import): read it all again.
const RELOAD_KINDS = ["layout", "map-created", "map-deleted", "rewritten"];
const ROBOT_POLL_MS = 5000;

class Page {
  constructor() {
    this.mapId = null;
    this.map = null;
    this.robots = [];
    this.loading = null; // the promise of the current full load
    this.queued = []; // change frames that arrived during a load
    this.fitted = false;
    this.lastChange = null;
    this.timers = {};
    this.tooltip = new RoomTooltip(this);
    this.view = new MapView($("#map"), {
      onObjectClick: (id) => this.details.show(id),
      onRoomHover: (id, event) => this.tooltip.show(id, event),
      onRoomLeave: () => this.tooltip.hide(),
    });
    this.details = new DetailsPanel(this);
    this.settings = new SettingsPanel(this);
    this.task = new TaskBox(this);
    this.robotDialog = new RobotDialog(this);
    this.live = new LiveFeed({
      onHello: () => this.reload(),
      onChange: (change) => this.onChange(change),
      onState: (state) => {
        const badge = $("#live-state");
        badge.dataset.state = state;
        badge.textContent = state;
      },
      onError: (message) => this.fail(message),
    });
    setTokenPrompt(askToken);
    $("#map-select").addEventListener("change", (event) => this.choose(event.target.value));
    $("#show-hidden").addEventListener("change", (event) => $("#map").classList.toggle("show-hidden", event.target.checked));
    $("#show-labels").addEventListener("change", (event) => $("#map").classList.toggle("show-labels", event.target.checked));
    $("#map").classList.toggle("show-labels", $("#show-labels").checked);
    $("#map").classList.toggle("show-hidden", $("#show-hidden").checked);
    $("#fit-view").addEventListener("click", () => this.view.fit());
    window.addEventListener("hashchange", () => {
      const wanted = new URLSearchParams(location.hash.slice(1)).get("map");
      if (wanted && wanted !== this.mapId) this.choose(wanted);
    });
  }

  async start() {
    let maps;
    try {
      maps = await readMaps();
    } catch (error) {
      this.fail(error.message);
      return;
    }
    const select = $("#map-select");
    select.replaceChildren(...maps.map((m) => Object.assign(document.createElement("option"), { value: m, textContent: m })));
    if (!maps.length) {
      this.note("No maps yet: PUT a layout to /maps/{map}, or run `vimantic demo`.");
      return;
    }
    const wanted = new URLSearchParams(location.hash.slice(1)).get("map");
    this.choose(maps.includes(wanted) ? wanted : maps[0]);
  }

  choose(mapId) {
    this.mapId = mapId;
    this.fitted = false;
    this.map = null;
    $("#map-select").value = mapId;
    history.replaceState(null, "", `#map=${encodeURIComponent(mapId)}`);
    this.details.hide();
    this.settings.edited = false; // what was typed for the other map is not this map's
    this.view.clear();
    this.fail(null);
    // The feed first: its hello means we are subscribed, then `reload` reads everything, so no change is missed.
    this.live.open(mapId);
    // Without a live feed (a proxy that drops websockets), still show the map, only not live.
    clearTimeout(this.timers.unlive);
    this.timers.unlive = setTimeout(() => {
      if (this.mapId === mapId && !this.map && !this.loading) this.reload();
    }, 3000);
    clearInterval(this.timers.robots);
    this.timers.robots = setInterval(() => this.refreshRobots(), ROBOT_POLL_MS);
  }

  /** Read the whole map again (on every (re)connection of the live feed and on layout changes). */
  reload() {
    const mapId = this.mapId;
    this.loading = (async () => {
      try {
        const [map, objects] = await Promise.all([readMap(mapId), readObjects(mapId)]);
        if (mapId !== this.mapId) return;
        this.map = map;
        this.view.setLayout(map);
        this.view.setObjects(objects);
        this.settings.fill(map.settings);
        if (!this.fitted) {
          this.view.fit();
          this.fitted = true;
        }
        this.note(map.rooms.length || objects.length ? null : "This map has no rooms and no objects yet.");
        await Promise.all([this.refreshRooms(), this.refreshRobots(), this.refreshGrid()]);
        this.keepDetails();
      } catch (error) {
        if (mapId === this.mapId) {
          if (error.status === 404) this.view.clear(); // the map is gone (deleted, or its graph dropped)
          this.fail(error.message);
        }
      } finally {
        if (mapId === this.mapId) {
          this.loading = null;
          const queued = this.queued.splice(0);
          for (const change of queued) this.onChange(change);
          this.updateCounts();
          // Says that everything of this map has been read and drawn once (the browser tests wait for it).
          document.body.dataset.loaded = mapId;
          document.body.dataset.loads = String(Number(document.body.dataset.loads ?? 0) + 1);
        }
      }
    })();
    return this.loading;
  }

  onChange(change) {
    if (change.map !== this.mapId) return;
    if (this.loading) {
      this.queued.push(change);
      return;
    }
    this.lastChange = new Date();
    if (change.kinds.includes("map-deleted")) {
      this.view.clear();
      this.fail(`map ${this.mapId} was deleted`);
      return;
    }
    if (change.kinds.some((k) => RELOAD_KINDS.includes(k))) {
      this.reload();
      return;
    }
    if (change.kinds.includes("settings")) {
      this.refreshSettings(); // which objects show depends on the thresholds: it reads them all again
    } else if (change.reload) {
      this.refreshObjects();
    } else {
      this.view.upsertObjects(change.objects);
      this.view.removeObjects(change.removed);
      const shown = this.details.id;
      if (shown !== null && change.removed.includes(shown)) this.details.hide();
      else if (shown !== null && change.objects.some((o) => o.id === shown)) this.later("details", 300, () => this.details.refresh());
    }
    if (change.robots.length) this.later("robots", 250, () => this.refreshRobots());
    if (change.detections) this.later("rooms", 1500, () => this.refreshRooms());
    this.updateCounts();
  }

  /** Run `fn` once after `ms`, however often it is asked for meanwhile. */
  later(name, ms, fn) {
    if (this.timers[name]) return;
    this.timers[name] = setTimeout(() => {
      this.timers[name] = null;
      fn();
    }, ms);
  }

  async refreshRooms() {
    const mapId = this.mapId;
    try {
      const rooms = await readRooms(mapId);
      if (rooms && mapId === this.mapId) this.view.setRoomInfo(rooms);
    } catch (error) {
      console.warn("room categories:", error.message);
    }
  }

  async refreshRobots() {
    const mapId = this.mapId;
    if (!mapId) return;
    try {
      const { robots } = await readRobots(mapId);
      if (mapId !== this.mapId) return;
      this.robots = robots;
      this.view.setRobots(robots);
      this.updateCounts();
    } catch (error) {
      console.warn("robots:", error.message);
    }
  }

  async refreshGrid() {
    const mapId = this.mapId;
    try {
      const grid = await readGrid(mapId);
      if (mapId === this.mapId) this.view.setGrid(grid);
    } catch (error) {
      console.warn("occupancy grid:", error.message);
    }
  }

  async refreshSettings() {
    try {
      await this.applySettings(await readSettings(this.mapId));
    } catch (error) {
      this.fail(error.message);
    }
  }

  /** New settings: fill the panel, and read the objects again (their `shown` flags follow the thresholds). */
  async applySettings(settings) {
    if (this.map) this.map.settings = settings;
    this.settings.fill(settings);
    await this.refreshObjects();
  }

  /** Read and draw every object of the map again (shown or not). */
  async refreshObjects() {
    const mapId = this.mapId;
    try {
      const objects = await readObjects(mapId);
      if (mapId !== this.mapId) return;
      this.view.setObjects(objects);
      this.updateCounts();
      this.keepDetails();
    } catch (error) {
      if (mapId === this.mapId) this.fail(error.message);
    }
  }

  /** After the objects were read again: close the details of an object that is gone, else read them again. */
  keepDetails() {
    const id = this.details.id;
    if (id === null) return;
    if (this.view.object(id)) this.details.show(id);
    else this.details.hide();
  }

  updateCounts() {
    if (!this.map) return;
    const all = this.view.objects.size;
    const shown = this.view.shownObjectCount();
    const plural = (n, word) => `${n} ${word}${n === 1 ? "" : "s"}`;
    const parts = [
      plural(this.map.rooms.length, "room"),
      `${plural(shown, "object")} shown (${all} in all)`,
      plural(this.robots.length, "robot"),
    ];
    if (this.lastChange) parts.push(`last change ${this.lastChange.toLocaleTimeString()}`);
    const counts = $("#counts");
    counts.textContent = parts.join(" · ");
    counts.dataset.shown = String(shown);
    counts.dataset.all = String(all);
  }

  say(message) {
    $("#counts").textContent = message;
    setTimeout(() => this.updateCounts(), 4000);
  }

  note(message) {
    const element = $("#empty-note");
    element.hidden = !message;
    element.textContent = message ?? "";
  }

  fail(message) {
    const element = $("#page-error");
    element.hidden = !message;
    element.textContent = message ?? "";
  }
}

const page = new Page();
window.vimantic = page; // for a person poking at it in the console, and for the browser tests
page.start();
