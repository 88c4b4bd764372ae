// Reading what the view shows, from the routes that answer it. Room inference, robots and the occupancy grid
// come from routes that a service may not have (an older version): each read falls back cleanly.

import { get, getOptional, mapPath, sparqlSelect } from "./api.js";

const MAP_BASE = "https://w3id.org/vimantic/map/";

export async function readMaps() {
  return (await get("/maps")).maps;
}

export function readMap(mapId) {
  return get(mapPath(mapId));
}

export async function readObjects(mapId) {
  return (await get(mapPath(mapId, "/objects?min_detections=1"))).objects;
}

export function readSettings(mapId) {
  return get(mapPath(mapId, "/settings"));
}

export function readObjectDetails(mapId, id, limit = 500) {
  return get(mapPath(mapId, `/objects/${id}?limit=${limit}`));
}

/** Room categories with their distribution and explanation, or null when the service does not infer them. */
export async function readRooms(mapId) {
  const data = await getOptional(mapPath(mapId, "/rooms"));
  if (!data) return null;
  const rooms = Array.isArray(data) ? data : data.rooms ?? [];
  return rooms.map(normaliseRoom);
}

/** A category as the page names it: "master room" for "master room", vm:MasterRoom or its full IRI. */
export function categoryName(value) {
  if (value == null) return null;
  if (typeof value === "object") return categoryName(value.label ?? value.category ?? value.iri ?? null);
  const text = String(value);
  if (!/[#/]/.test(text)) return text;
  return text.replace(/^.*[#/]/, "").replace(/([a-z])([A-Z])/g, "$1 $2").toLowerCase();
}

function normaliseRoom(room) {
  let distribution = room.distribution ?? room.probabilities ?? null;
  if (Array.isArray(distribution)) {
    distribution = Object.fromEntries(distribution.map((d) => [categoryName(d.category ?? d.class_iri), d.probability]));
  }
  if (distribution) distribution = Object.fromEntries(Object.entries(distribution).map(([k, p]) => [categoryName(k), Number(p)]));
  if (distribution && !Object.keys(distribution).length) distribution = null;
  const best = room.best ? { category: categoryName(room.best.category), probability: room.best.probability } : null;
  let source = null;
  if (room.asserted) source = "asserted by the layout";
  else if (room.crisp?.length) source = "entailed (OWL)";
  else if (room.inferred) source = "inferred";
  else if (best) source = "most probable, below the threshold";
  return {
    id: room.id ?? room.room,
    category: categoryName(room.category ?? room.inferred ?? null),
    best,
    source,
    distribution,
    explanation: explain(room.explanation ?? room.why),
    issues: (room.issues ?? []).map((i) => i.message ?? String(i)),
  };
}

/** The reasons for a room's category, as a line of text: OWL conditions met, then the objects that weighed most. */
function explain(value) {
  if (value == null) return null;
  if (typeof value === "string") return value;
  if (Array.isArray(value)) return value.map(explain).filter(Boolean).join("; ");
  if (typeof value !== "object") return String(value);
  const objects = (list, n = 3) => (list ?? [])
    .slice().sort((a, b) => (b.contribution ?? 0) - (a.contribution ?? 0)).slice(0, n)
    .map((o) => `${o.category} #${o.id}${o.contribution != null ? ` (${o.contribution >= 0 ? "+" : ""}${Number(o.contribution).toFixed(1)})` : ""}`)
    .join(", ");
  const parts = [];
  for (const c of value.crisp ?? []) parts.push(`${categoryName(c.category)} by OWL: ${(c.via ?? []).join(", ")}${c.objects?.length ? ` — ${objects(c.objects)}` : ""}`);
  for (const c of (value.probabilistic ?? []).slice(0, 2)) {
    parts.push(`${categoryName(c.category)} ${Number(c.probability).toFixed(2)}${c.objects?.length ? `: ${objects(c.objects)}` : ""}`);
  }
  if (parts.length) return parts.join("; ");
  return value.text ?? value.summary ?? null;
}

const ROBOTS_QUERY = `PREFIX vm: <https://w3id.org/vimantic/ontology#>
PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
SELECT ?name ?x ?y ?yaw ?lastSeen WHERE {
  ?robot a vm:Robot ; rdfs:label ?name .
  OPTIONAL { ?robot vm:x ?x ; vm:y ?y ; vm:yaw ?yaw }
  OPTIONAL { ?robot vm:lastSeen ?lastSeen }
}`;

/** The map's robots with pose and connection state: from `GET /maps/{map}/robots`, else from the store. */
export async function readRobots(mapId) {
  const data = await getOptional(mapPath(mapId, "/robots"));
  if (data) {
    const robots = Array.isArray(data) ? data : data.robots ?? [];
    return { source: "route", robots: robots.map(normaliseRobot) };
  }
  const rows = await sparqlSelect(ROBOTS_QUERY, MAP_BASE + mapId);
  return {
    source: "store",
    robots: rows.map((r) => ({
      name: r.name,
      x: r.x == null ? null : Number(r.x),
      y: r.y == null ? null : Number(r.y),
      yaw: r.yaw == null ? 0 : Number(r.yaw),
      connected: null,
      state: r.lastSeen ? `seen ${since(Date.parse(r.lastSeen) / 1000)}` : null,
    })),
  };
}

function normaliseRobot(robot) {
  const pose = robot.pose ?? robot.position ?? null;
  const lastSeen = robot.last_seen ?? robot.lastSeen ?? null;
  const seen = typeof lastSeen === "number" ? `seen ${since(lastSeen)}` : null;
  // A robot that only ever posted to /ingest has no connection: neither connected nor disconnected.
  const linked = robot.transport != null || robot.connected === true;
  const connected = linked ? Boolean(robot.connected) : null;
  let state = seen;
  if (connected === true) state = robot.transport ? `connected (${robot.transport})` : "connected";
  else if (connected === false) state = robot.last_error ? `disconnected: ${robot.last_error}` : "disconnected";
  return { name: robot.name, x: pose?.x ?? null, y: pose?.y ?? null, yaw: pose?.yaw ?? 0, connected, state };
}

export function since(stamp) {
  const seconds = Math.max(0, Date.now() / 1000 - stamp);
  if (seconds < 90) return `${Math.round(seconds)} s ago`;
  if (seconds < 5400) return `${Math.round(seconds / 60)} min ago`;
  return new Date(stamp * 1000).toLocaleString();
}

/** The occupancy grid as an image with its placement, or null when the map has none (or the service has no grids). */
export async function readGrid(mapId) {
  const info = await getOptional(mapPath(mapId, "/grid"));
  if (!info || !info.resolution) return null;
  // `GET …/grid` gives the map_server metadata; `GET …/grid.png` the picture (its checksum keeps caches honest).
  const href = `${mapPath(mapId, "/grid.png")}?v=${encodeURIComponent(info.sha256 ?? "")}`;
  return { href, origin: info.origin, resolution: info.resolution, width: info.width, height: info.height };
}
