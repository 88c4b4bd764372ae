// The top-down view: one SVG in map units (metres). The map frame is REP 103 (x right, y up); SVG's y points
// down, so a map point (x, y) is drawn at (x, -y) and a yaw θ (counter-clockwise) as rotate(-θ).

const SVG = "http://www.w3.org/2000/svg";
const DEG = 180 / Math.PI;

export const ROOM_COLOURS = {
  kitchen: "#f4a261", bathroom: "#8ecae6", bedroom: "#b5e48c", "master room": "#74c69d", "living room": "#ffd166",
  corridor: "#d0d0d0", "dressing room": "#cdb4db", hall: "#e9c46a",
};
const UNKNOWN_ROOM = "#eeeeee";

function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(SVG, name);
  for (const [key, value] of Object.entries(attrs)) node.setAttribute(key, String(value));
  if (parent) parent.appendChild(node);
  return node;
}

function fmt(value, digits = 2) {
  return Number(value).toFixed(digits);
}

/** A stable colour for an object category. */
export function categoryColour(category) {
  let hash = 0;
  for (const ch of category) hash = (hash * 31 + ch.codePointAt(0)) >>> 0;
  return `hsl(${hash % 360} 65% 50%)`;
}

export function roomColour(category) {
  return (category && ROOM_COLOURS[category]) || UNKNOWN_ROOM;
}

/** Whether the map shows an object (a service without the flag showed every object it listed). */
export function isShown(object) {
  return object.shown !== false;
}

export function objectLabel(object) {
  return `${object.category} ${fmt(object.score)} ×${object.detections}`;
}

export class MapView {
  constructor(svg, { onObjectClick = () => {}, onRoomHover = () => {}, onRoomLeave = () => {} } = {}) {
    this.svg = svg;
    this.layers = Object.fromEntries(
      ["grid", "rooms", "doors", "detections", "objects", "task", "robots"].map((n) => [n, svg.querySelector(`#layer-${n}`)]),
    );
    this.objects = new Map(); // id -> {data, node}
    this.rooms = new Map(); // id -> {data, polygon, label}
    this.selected = null;
    this.bounds = null;
    this.box = { x: -5, y: -5, w: 10, h: 10 };
    this.callbacks = { onObjectClick, onRoomHover, onRoomLeave };
    this.#panZoom();
    window.addEventListener("resize", () => this.#applyBox());
    this.layers.objects.addEventListener("click", (event) => {
      if (this.dragged) return;
      const node = event.target.closest(".object");
      if (node) this.callbacks.onObjectClick(Number(node.dataset.id));
    });
    this.layers.rooms.addEventListener("pointermove", (event) => {
      const node = event.target.closest(".room");
      if (node) this.callbacks.onRoomHover(node.dataset.id, event);
    });
    this.layers.rooms.addEventListener("pointerleave", () => this.callbacks.onRoomLeave());
  }

  // ------------------------------------------------------------------ layout
  clear() {
    for (const layer of Object.values(this.layers)) layer.replaceChildren();
    this.objects.clear();
    this.rooms.clear();
    this.selected = null;
    this.bounds = null;
  }

  setLayout(map) {
    this.clear();
    let minX = Infinity, minY = Infinity, maxX = -Infinity, maxY = -Infinity;
    for (const room of map.rooms) {
      const points = room.polygon.map(([x, y]) => {
        minX = Math.min(minX, x); maxX = Math.max(maxX, x); minY = Math.min(minY, y); maxY = Math.max(maxY, y);
        return `${x},${-y}`;
      });
      const polygon = el("polygon", { class: "room", points: points.join(" "), "data-id": room.id }, this.layers.rooms);
      const [cx, cy] = centroid(room.polygon);
      const label = el("text", { class: "room-label", x: cx, y: -cy, "text-anchor": "middle" }, this.layers.rooms);
      this.rooms.set(room.id, { data: { id: room.id, asserted: room.category, category: room.category }, polygon, label });
      this.#paintRoom(room.id);
    }
    for (const door of map.doors) {
      el("circle", { class: "door", cx: door.at[0], cy: -door.at[1], r: 0.08, "data-rooms": door.rooms.join(" ") }, this.layers.doors);
    }
    this.bounds = Number.isFinite(minX) ? { minX, minY, maxX, maxY } : null;
  }

  /** Room categories as inferred: [{id, category, distribution: {label: p}, explanation}]. */
  setRoomInfo(rooms) {
    for (const info of rooms) {
      const room = this.rooms.get(info.id);
      if (!room) continue;
      Object.assign(room.data, info, { category: info.category ?? room.data.asserted });
      this.#paintRoom(info.id);
    }
  }

  roomInfo(id) {
    return this.rooms.get(id)?.data ?? null;
  }

  #paintRoom(id) {
    const { data, polygon, label } = this.rooms.get(id);
    polygon.setAttribute("fill", roomColour(data.category));
    polygon.dataset.category = data.category ?? "";
    const p = data.distribution && data.category ? data.distribution[data.category] : null;
    label.textContent = data.category ? `${id} · ${data.category}${p != null ? ` ${fmt(p)}` : ""}` : id;
  }

  /** The occupancy grid under the rooms: {href, origin: [x, y], resolution, width, height} (ROS map_server). */
  setGrid(grid) {
    this.layers.grid.replaceChildren();
    if (!grid) return;
    const w = grid.width * grid.resolution, h = grid.height * grid.resolution;
    // Row 0 of a map_server image is its top edge (largest y); `origin` is its lower-left corner.
    const [ox, oy, oyaw = 0] = grid.origin;
    el("image", {
      href: grid.href, x: ox, y: -(oy + h), width: w, height: h, preserveAspectRatio: "none",
      transform: `rotate(${-oyaw * DEG} ${ox} ${-oy})`,
    }, this.layers.grid);
    if (!this.bounds) this.bounds = { minX: grid.origin[0], minY: grid.origin[1], maxX: grid.origin[0] + w, maxY: grid.origin[1] + h };
  }

  // ------------------------------------------------------------------ objects
  /** Every object of the map, shown or not: the service's `shown` flag decides (existence above the threshold in
   * the default mode, γ detections in the paper's); the others are drawn hidden, for the "hidden objects" toggle. */
  setObjects(objects) {
    this.layers.objects.replaceChildren();
    this.objects.clear();
    const fragment = document.createDocumentFragment();
    for (const object of objects) fragment.appendChild(this.#objectNode(object));
    this.layers.objects.appendChild(fragment);
  }

  upsertObjects(objects) {
    for (const object of objects) {
      const current = this.objects.get(object.id);
      const node = this.#objectNode(object);
      node.classList.add("fresh");
      if (current) current.node.replaceWith(node);
      else this.layers.objects.appendChild(node);
    }
  }

  removeObjects(ids) {
    for (const id of ids) {
      const current = this.objects.get(id);
      if (!current) continue;
      current.node.remove();
      this.objects.delete(id);
      if (this.selected === id) this.select(null);
    }
  }

  object(id) {
    return this.objects.get(id)?.data ?? null;
  }

  shownObjectCount() {
    let count = 0;
    for (const { data } of this.objects.values()) if (isShown(data)) count += 1;
    return count;
  }

  #objectNode(object) {
    const g = el("g", { class: "object", "data-id": object.id, "data-category": object.category, transform: `translate(${object.position.x},${-object.position.y})` });
    if (!isShown(object)) g.classList.add("not-shown");
    if (object.id === this.selected) g.classList.add("selected");
    const { x: sx, y: sy } = object.size;
    el("rect", { x: -sx / 2, y: -sy / 2, width: sx, height: sy, fill: categoryColour(object.category), transform: `rotate(${-object.yaw * DEG})` }, g);
    const text = el("text", { y: -(Math.max(sx, sy) / 2 + 0.05), "text-anchor": "middle" }, g);
    text.textContent = objectLabel(object);
    const title = el("title", {}, g);
    title.textContent = `#${object.id} ${objectLabel(object)}`;
    this.objects.set(object.id, { data: object, node: g });
    return g;
  }

  select(id) {
    if (this.selected !== null) this.objects.get(this.selected)?.node.classList.remove("selected");
    this.selected = id;
    if (id !== null) this.objects.get(id)?.node.classList.add("selected");
    if (id === null) this.layers.detections.replaceChildren();
  }

  /** Dots where the selected object's detections were (their box centres). */
  showDetections(detections) {
    const fragment = document.createDocumentFragment();
    for (const d of detections) el("circle", { class: "detection-dot", cx: d.position.x, cy: -d.position.y, r: 0.025 }, fragment);
    this.layers.detections.replaceChildren(fragment);
  }

  // ------------------------------------------------------------------ robots
  /** [{name, x, y, yaw, state}] where state is e.g. "connected", "disconnected", or a last-seen note. */
  setRobots(robots) {
    const fragment = document.createDocumentFragment();
    for (const robot of robots) {
      if (robot.x == null || robot.y == null) continue;
      const g = el("g", { class: "robot", "data-name": robot.name, transform: `translate(${robot.x},${-robot.y})` }, fragment);
      if (robot.connected === false) g.classList.add("disconnected");
      el("path", { d: "M0.32,0 L-0.2,0.2 L-0.08,0 L-0.2,-0.2 Z", transform: `rotate(${-(robot.yaw ?? 0) * DEG})` }, g);
      const text = el("text", { y: 0.42, "text-anchor": "middle" }, g);
      text.textContent = robot.state ? `${robot.name} · ${robot.state}` : robot.name;
    }
    this.layers.robots.replaceChildren(fragment);
  }

  // ------------------------------------------------------------------ task answers
  showTask(answer) {
    this.clearTask();
    const start = answer.start;
    answer.candidates.forEach((c, rank) => {
      el("line", { class: rank === 0 ? "task-line best" : "task-line", x1: start.x, y1: -start.y, x2: c.position.x, y2: -c.position.y }, this.layers.task);
      const text = el("text", { class: "task-rank", x: c.position.x + 0.12, y: -c.position.y - 0.12 }, this.layers.task);
      text.textContent = String(rank + 1);
      this.objects.get(c.id)?.node.classList.add("candidate");
    });
    for (const place of answer.candidates.length ? [] : answer.places ?? []) {
      el("line", { class: "task-line place", x1: start.x, y1: -start.y, x2: place.position.x, y2: -place.position.y }, this.layers.task);
      el("circle", { class: "task-place", cx: place.position.x, cy: -place.position.y, r: 0.15 }, this.layers.task);
    }
    el("circle", { class: "task-start", cx: start.x, cy: -start.y, r: 0.08 }, this.layers.task);
  }

  clearTask() {
    this.layers.task.replaceChildren();
    for (const node of this.layers.objects.querySelectorAll(".candidate")) node.classList.remove("candidate");
  }

  // ------------------------------------------------------------------ pan and zoom
  fit() {
    const b = this.bounds;
    if (!b) return;
    const margin = 0.6;
    this.box = { x: b.minX - margin, y: -b.maxY - margin, w: b.maxX - b.minX + 2 * margin, h: b.maxY - b.minY + 2 * margin };
    this.#applyBox();
  }

  #applyBox() {
    const { x, y, w, h } = this.box;
    this.svg.setAttribute("viewBox", `${x} ${y} ${w} ${h}`);
    // Text keeps its size on screen whatever the zoom: one CSS pixel in map units (preserveAspectRatio "meet").
    const width = this.svg.clientWidth || 800, height = this.svg.clientHeight || 600;
    this.svg.style.setProperty("--px", `${Math.max(w / width, h / height)}px`);
  }

  #toWorld(clientX, clientY) {
    const point = new DOMPoint(clientX, clientY).matrixTransform(this.svg.getScreenCTM().inverse());
    return { x: point.x, y: point.y };
  }

  #panZoom() {
    this.svg.addEventListener("wheel", (event) => {
      event.preventDefault();
      const at = this.#toWorld(event.clientX, event.clientY);
      const factor = Math.exp(Math.max(-1, Math.min(1, event.deltaY * 0.0015)));
      const b = this.box;
      this.box = { x: at.x - (at.x - b.x) * factor, y: at.y - (at.y - b.y) * factor, w: b.w * factor, h: b.h * factor };
      this.#applyBox();
    }, { passive: false });
    let from = null;
    this.svg.addEventListener("pointerdown", (event) => {
      if (event.button !== 0) return;
      from = { x: event.clientX, y: event.clientY, box: { ...this.box }, ctm: this.svg.getScreenCTM() };
      this.dragged = false;
    });
    this.svg.addEventListener("pointermove", (event) => {
      if (!from) return;
      const dx = event.clientX - from.x, dy = event.clientY - from.y;
      if (!this.dragged && Math.hypot(dx, dy) < 4) return;
      if (!this.dragged) {
        this.dragged = true;
        this.svg.setPointerCapture(event.pointerId);
        this.svg.classList.add("panning");
      }
      this.box = { ...from.box, x: from.box.x - dx / from.ctm.a, y: from.box.y - dy / from.ctm.d };
      this.#applyBox();
    });
    const end = () => {
      from = null;
      this.svg.classList.remove("panning");
      // The click that ends a drag comes after pointerup: forget the drag once it has been seen.
      setTimeout(() => { this.dragged = false; }, 0);
    };
    this.svg.addEventListener("pointerup", end);
    this.svg.addEventListener("pointercancel", end);
  }
}

function centroid(polygon) {
  let area = 0, cx = 0, cy = 0;
  for (let i = 0; i < polygon.length; i += 1) {
    const [x0, y0] = polygon[i];
    const [x1, y1] = polygon[(i + 1) % polygon.length];
    const cross = x0 * y1 - x1 * y0;
    area += cross; cx += (x0 + x1) * cross; cy += (y0 + y1) * cross;
  }
  if (Math.abs(area) < 1e-12) return polygon[0];
  return [cx / (3 * area), cy / (3 * area)];
}
