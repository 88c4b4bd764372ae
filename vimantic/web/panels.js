// The side panel and dialogs: object details, map settings, the task box, connecting a robot, the token,
// and the room tooltip. Every value from the service is put in with textContent, never as HTML.

import { ApiError, mapPath, write } from "./api.js";
import { readObjectDetails } from "./sources.js";

const $ = (selector) => document.querySelector(selector);

function node(tag, text, attrs = {}) {
  const element = document.createElement(tag);
  if (text != null) element.textContent = String(text);
  for (const [key, value] of Object.entries(attrs)) element.setAttribute(key, value);
  return element;
}

function status(element, text, kind = "") {
  element.textContent = text;
  element.className = `status ${kind}`.trim();
}

const f2 = (v) => Number(v).toFixed(2);
const time = (stamp) => new Date(stamp * 1000).toISOString().replace("T", " ").replace(/\.\d+Z$/, "Z");

// ---------------------------------------------------------------------------------------------- token
/** Ask for the token in a dialog; resolves to it, or null when cancelled. */
export function askToken(reason) {
  const dialog = $("#token-dialog");
  const form = $("#token-form");
  $("#token-status").textContent = reason ?? "";
  form.elements.token.value = "";
  return new Promise((resolve) => {
    const finish = (value) => {
      form.removeEventListener("submit", submit);
      $("#token-cancel").removeEventListener("click", cancel);
      dialog.removeEventListener("cancel", cancel);
      dialog.close();
      resolve(value);
    };
    const submit = (event) => {
      event.preventDefault();
      finish(form.elements.token.value.trim() || null);
    };
    const cancel = (event) => {
      event.preventDefault();
      finish(null);
    };
    form.addEventListener("submit", submit);
    $("#token-cancel").addEventListener("click", cancel);
    dialog.addEventListener("cancel", cancel);
    dialog.showModal();
  });
}

// ---------------------------------------------------------------------------------------------- details
export class DetailsPanel {
  constructor(page) {
    this.page = page;
    this.id = null;
    this.section = $("#details");
    $("#remove-object").addEventListener("click", () => this.remove());
  }

  async show(id) {
    const { mapId, view } = this.page;
    this.id = id;
    view.select(id);
    this.section.hidden = false;
    status($("#details-status"), "loading…");
    let details;
    try {
      details = await readObjectDetails(mapId, id);
    } catch (error) {
      if (this.id !== id) return;
      status($("#details-status"), error.message, "error");
      return;
    }
    if (this.id !== id || this.page.mapId !== mapId) return;
    this.render(details);
  }

  render({ object, detections, detections_total: total }) {
    $("#details-title").textContent = `#${object.id} ${object.category}`;
    const fused = object.existence != null; // default mode: existence and a category distribution
    const props = [
      ["category", object.category],
      ["class", object.class_iri.replace(/^.*#/, "vm:")],
      ["position", `${f2(object.position.x)}, ${f2(object.position.y)}, ${f2(object.position.z)} m`],
      ["yaw", `${(object.yaw * 180 / Math.PI).toFixed(1)}°`],
      ["size", `${f2(object.size.x)} × ${f2(object.size.y)} × ${f2(object.size.z)} m`],
      [fused ? "score (posterior)" : "score (mean)", f2(object.score)],
      ["detections", String(object.detections)],
      ["shown", shownText(object, this.page.map?.settings)],
      ...(fused ? [["existence", f2(object.existence)]] : []),
      ...(object.categories ? [["categories", distribution(object.categories)]] : []),
      ["room", object.room ?? "—"],
      ["first seen", time(object.first_seen)],
      ["last seen", time(object.last_seen)],
    ];
    const dl = $("#details-props");
    dl.replaceChildren(...props.flatMap(([k, v]) => [node("dt", k), v instanceof Node ? v : node("dd", v)]));
    $("#details-count").textContent = total > detections.length ? `(newest ${detections.length} of ${total})` : `(${total})`;
    const fragment = document.createDocumentFragment();
    for (const d of detections) {
      const row = node("tr");
      const box = `${f2(d.position.x)} ${f2(d.position.y)} ${f2(d.position.z)} · ${(d.yaw * 180 / Math.PI).toFixed(0)}° · ${f2(d.size.x)}×${f2(d.size.y)}×${f2(d.size.z)}`;
      for (const cell of [time(d.time), d.robot, d.seq, d.label, f2(d.score), box]) row.appendChild(node("td", cell));
      fragment.appendChild(row);
    }
    $("#detections-table tbody").replaceChildren(fragment);
    this.page.view.showDetections(detections);
    status($("#details-status"), "");
  }

  /** The object changed while shown (a live update): read it again. */
  refresh() {
    if (this.id !== null) this.show(this.id);
  }

  hide() {
    this.id = null;
    this.section.hidden = true;
    this.page.view.select(null);
  }

  async remove() {
    const { mapId, view } = this.page;
    const id = this.id;
    if (id === null) return;
    status($("#details-status"), "removing…");
    try {
      const answer = await write("DELETE", mapPath(mapId, `/objects/${id}`));
      view.removeObjects([id]);
      this.page.updateCounts();
      this.hide();
      this.page.say(`removed #${answer.removed} (${answer.category}) from the map`);
    } catch (error) {
      status($("#details-status"), `not removed: ${error.message}`, "error");
    }
  }
}

/** Whether the map shows the object, and why: its existence against the threshold, or its detections against γ. */
function shownText(object, settings) {
  const hidden = object.shown === false;
  const [answer, sign] = hidden ? ["no", "<"] : ["yes", "≥"];
  if (!settings) return answer;
  if (settings.mode === "paper") return `${answer}: ${object.detections} detections ${sign} γ = ${settings.gamma}`;
  if (object.existence != null) return `${answer}: existence ${f2(object.existence)} ${sign} ${f2(settings.existence_threshold)}`;
  return answer;
}

/** The most probable categories as bars, most probable first: a `dd` of `.bar` rows. */
function distribution(categories) {
  const dd = node("dd", null, { id: "details-categories" });
  for (const [category, p] of Object.entries(categories).sort((a, b) => b[1] - a[1])) {
    const bar = node("div", null, { class: "bar" });
    const fill = node("span", null, { class: "fill" });
    fill.style.width = `${Math.round(p * 100)}px`;
    bar.append(fill, node("span", `${category} ${f2(p)}`));
    dd.appendChild(bar);
  }
  return dd;
}

// ---------------------------------------------------------------------------------------------- settings
/** The numeric settings, as `PUT /maps/{map}/settings` names them: the default fusion's, then the paper's. */
const NUMBER_SETTINGS = ["existence_threshold", "fusion_min_score", "fusion_max_distance", "min_score", "max_distance", "merge_distance", "gamma"];

export class SettingsPanel {
  constructor(page) {
    this.page = page;
    this.form = $("#settings-form");
    this.settings = null; // as last read: PUT replaces every setting, so what the form does not edit (the camera) is sent back
    this.edited = false; // changed by the person and not saved yet: live updates leave the fields alone
    this.form.addEventListener("submit", (event) => {
      event.preventDefault();
      this.save();
    });
    for (const type of ["input", "change"]) this.form.addEventListener(type, () => { this.edited = true; });
    this.form.elements.mode.addEventListener("change", () => this.#greyOut());
  }

  fill(settings) {
    this.settings = settings;
    $("#settings-camera").textContent = cameraText(settings.camera);
    if (this.edited) return; // do not overwrite what is being typed
    const e = this.form.elements;
    e.mode.value = settings.mode ?? "default";
    for (const key of NUMBER_SETTINGS) if (settings[key] != null) e[key].value = settings[key];
    e.negative_evidence.checked = Boolean(settings.negative_evidence);
    this.#greyOut();
  }

  /** Every setting, the fields of the other mode included (greyed out, they still apply when the mode changes). */
  body() {
    const e = this.form.elements;
    const body = { mode: e.mode.value };
    for (const key of NUMBER_SETTINGS) body[key] = Number(e[key].value);
    body.negative_evidence = e.negative_evidence.checked;
    body.camera = this.settings?.camera ?? null;
    return body;
  }

  async save() {
    const line = $("#settings-status");
    status(line, "saving…");
    try {
      const saved = await write("PUT", mapPath(this.page.mapId, "/settings"), this.body());
      this.edited = false;
      await this.page.applySettings(saved);
      status(line, "saved", "ok");
    } catch (error) {
      status(line, `not saved: ${error.message}`, "error");
    }
  }

  #greyOut() {
    const mode = this.form.elements.mode.value;
    for (const fieldset of this.form.querySelectorAll("fieldset[data-mode]")) fieldset.disabled = fieldset.dataset.mode !== mode;
  }
}

function cameraText(camera) {
  if (!camera) return "camera: none set (negative evidence only from robots that send theirs)";
  const deg = (radians) => `${(radians * 180 / Math.PI).toFixed(0)}°`;
  return `camera of robots that send none: ${deg(camera.hfov)} × ${deg(camera.vfov)}, ${f2(camera.min_range)}–${f2(camera.max_range)} m, at ${f2(camera.z)} m, yaw ${deg(camera.yaw)}`;
}

// ---------------------------------------------------------------------------------------------- robots
export class RobotDialog {
  constructor(page) {
    this.page = page;
    this.dialog = $("#robot-dialog");
    this.form = $("#robot-form");
    $("#connect-robot").addEventListener("click", () => {
      status($("#robot-status"), "");
      this.dialog.showModal();
    });
    $("#robot-cancel").addEventListener("click", () => this.dialog.close());
    this.form.addEventListener("submit", (event) => {
      event.preventDefault();
      this.connect();
    });
  }

  async connect() {
    const name = this.form.elements.name.value.trim();
    const url = this.form.elements.url.value.trim();
    const line = $("#robot-status");
    if (!/^wss?:\/\//i.test(url)) {
      status(line, "the rosbridge URL starts with ws:// or wss:// (e.g. ws://robot.local:9090)", "error");
      return;
    }
    status(line, "connecting…");
    const path = mapPath(this.page.mapId, "/robots");
    try {
      await write("POST", path, { name, url });
      status(line, `asked the service to connect to ${name} at ${url}`, "ok");
      this.page.refreshRobots();
    } catch (error) {
      if (error instanceof ApiError && (error.status === 404 || error.status === 405)) {
        status(line, `this service cannot connect out to robots: POST ${path} answered ${error.status} (${error.message})`, "error");
      } else {
        status(line, `not connected: ${error.message}`, "error");
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------- task box
/** "find bottle from robot r1", "find a cup from 1.5, 2", "bottle": {category, robot} or {category, from}. */
export function parseTask(text, robots) {
  const match = /^\s*(?:find|where\s+is|where's|bring(?:\s+me)?)?\s*(?:an?\s+|the\s+)?(.+?)(?:\s+from\s+(?:robot\s+)?(.+?))?\s*$/i.exec(text);
  if (!match || !match[1]) throw new Error('ask like "find bottle from robot r1" or "find cup from 1.5, 2"');
  const category = match[1].trim();
  const from = match[2]?.trim();
  if (from) {
    const point = /^\(?\s*(-?\d+(?:\.\d+)?)\s*[, ]\s*(-?\d+(?:\.\d+)?)\s*\)?$/.exec(from);
    if (point) return { category, from: { x: Number(point[1]), y: Number(point[2]) } };
    return { category, robot: from };
  }
  const placed = robots.find((r) => r.x != null);
  if (!placed) throw new Error(`say where from: "find ${category} from robot NAME" or "from X, Y" (no robot has a pose)`);
  return { category, robot: placed.name };
}

export class TaskBox {
  constructor(page) {
    this.page = page;
    this.result = $("#task-result");
    $("#task-form").addEventListener("submit", (event) => {
      event.preventDefault();
      this.ask($("#task-input").value);
    });
  }

  async ask(text) {
    const { mapId, view } = this.page;
    view.clearTask();
    if (!text.trim()) {
      this.result.replaceChildren();
      return;
    }
    let body;
    try {
      body = parseTask(text, this.page.robots);
    } catch (error) {
      this.result.replaceChildren(node("p", error.message, { class: "error" }));
      return;
    }
    this.result.replaceChildren(node("p", "asking…", { class: "status" }));
    let answer;
    try {
      answer = await write("POST", mapPath(mapId, "/tasks/find-object"), { ...body, limit: 5 });
    } catch (error) {
      this.result.replaceChildren(node("p", error.message, { class: "error" }));
      return;
    }
    const from = answer.robot ? `robot ${answer.robot}` : `(${f2(answer.start.x)}, ${f2(answer.start.y)})`;
    const over = answer.via ? ` over ${answer.via}` : "";
    const places = answer.places ?? [];
    if (!answer.candidates.length && !places.length) {
      this.result.replaceChildren(node("p", `no ${answer.category} is known in this map (from ${from})`, { class: "status" }));
      return;
    }
    view.showTask(answer);
    if (!answer.candidates.length) {
      // None seen yet: where the priors say to look.
      const list = node("ol", null, { id: "task-places" });
      for (const place of places) {
        const where = place.kind === "surface" ? `on the ${place.category}${place.surface_id != null ? ` #${place.surface_id}` : ""}` : `in a ${place.category}`;
        list.appendChild(node("li", `${where}${place.room ? ` in ${place.room}` : ""}: likelihood ${f2(place.likelihood)}, ${distance(place)}`));
      }
      this.result.replaceChildren(node("p", `no ${answer.category} seen yet; likely places from ${from}${over}:`), list);
      return;
    }
    const list = node("ol", null, { id: "task-candidates" });
    for (const c of answer.candidates) {
      const item = node("li", `${c.category} #${c.id}${c.room ? ` in ${c.room}` : ""}: ${distance(c)}, score ${f2(c.score)}`);
      item.dataset.id = String(c.id);
      item.style.cursor = "pointer";
      item.addEventListener("click", () => this.page.details.show(c.id));
      list.appendChild(item);
    }
    this.result.replaceChildren(node("p", `${answer.category}, best first from ${from}${over}:`), list);
  }
}

/** "7.45 m path (5.10 m straight)", or the straight distance alone when no path length was measured. */
function distance(item) {
  if (item.path_length == null && "path_length" in item) return `unreachable (${f2(item.distance)} m straight)`;
  if (item.path_length == null || Math.abs(item.path_length - item.distance) < 0.005) return `${f2(item.distance)} m`;
  return `${f2(item.path_length)} m path (${f2(item.distance)} m straight)`;
}

// ---------------------------------------------------------------------------------------------- room tooltip
export class RoomTooltip {
  constructor(page) {
    this.page = page;
    this.box = $("#tooltip");
  }

  show(id, event) {
    const info = this.page.view.roomInfo(id);
    if (!info) return;
    const parts = [node("h4", id)];
    const source = info.source ?? (info.asserted ? "asserted by the layout" : null);
    if (info.category) parts.push(node("div", source ? `${info.category} (${source})` : info.category));
    else if (info.best) parts.push(node("div", `${info.best.category}? (${source ?? "most probable"})`));
    else parts.push(node("div", "category not known yet"));
    if (info.distribution) {
      const entries = Object.entries(info.distribution).sort((a, b) => b[1] - a[1]).slice(0, 6);
      for (const [category, p] of entries) {
        const bar = node("div", null, { class: "bar" });
        const fill = node("span", null, { class: "fill" });
        fill.style.width = `${Math.round(p * 120)}px`;
        bar.append(fill, node("span", `${category} ${f2(p)}`));
        parts.push(bar);
      }
    }
    if (info.explanation) parts.push(node("div", info.explanation, { class: "why" }));
    for (const issue of info.issues ?? []) parts.push(node("div", issue, { class: "error" }));
    this.box.replaceChildren(...parts);
    const pane = $("#view-pane").getBoundingClientRect();
    this.box.style.left = `${event.clientX - pane.left + 14}px`;
    this.box.style.top = `${event.clientY - pane.top + 14}px`;
    this.box.hidden = false;
  }

  hide() {
    this.box.hidden = true;
  }
}
