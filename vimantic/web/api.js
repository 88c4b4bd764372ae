// The HTTP API as the page uses it: JSON in and out, errors as ApiError, the bearer token asked for once.

export class ApiError extends Error {
  constructor(status, message) {
    super(message);
    this.status = status;
  }
}

const TOKEN_KEY = "vimantic.token";
let askToken = async () => null;

/** How to ask the person for the token when a write answers 401 (set by the page). */
export function setTokenPrompt(prompt) {
  askToken = prompt;
}

function token() {
  return sessionStorage.getItem(TOKEN_KEY);
}

export function mapPath(mapId, rest = "") {
  return `/maps/${encodeURIComponent(mapId)}${rest}`;
}

async function send(method, path, body, auth, accept = "application/json") {
  const headers = { Accept: accept };
  if (body !== undefined) headers["Content-Type"] = "application/json";
  if (auth && token()) headers.Authorization = `Bearer ${token()}`;
  let response;
  try {
    response = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  } catch (error) {
    throw new ApiError(0, `the service cannot be reached (${error.message})`);
  }
  const text = await response.text();
  let data = null;
  if (text) {
    try {
      data = JSON.parse(text);
    } catch {
      data = null;
    }
  }
  if (!response.ok) {
    const message = data && typeof data.error === "string" ? data.error : `${method} ${path} answered ${response.status}`;
    throw new ApiError(response.status, message);
  }
  return data;
}

/** GET a JSON document. */
export function get(path) {
  return send("GET", path, undefined, false);
}

/** A write (POST, PUT, DELETE): with the token when one is known; on 401 ask for it and try once more. */
export async function write(method, path, body) {
  try {
    return await send(method, path, body, true);
  } catch (error) {
    if (!(error instanceof ApiError) || error.status !== 401) throw error;
    const given = await askToken(error.message);
    if (!given) throw new ApiError(401, "cancelled: this write needs the service's token");
    sessionStorage.setItem(TOKEN_KEY, given);
    try {
      return await send(method, path, body, true);
    } catch (again) {
      if (again instanceof ApiError && again.status === 401) sessionStorage.removeItem(TOKEN_KEY);
      throw again;
    }
  }
}

/** GET that answers `fallback` when the route does not exist (yet) on this service. */
export async function getOptional(path, fallback = null) {
  try {
    return await get(path);
  } catch (error) {
    if (error instanceof ApiError && (error.status === 404 || error.status === 405)) return fallback;
    throw error;
  }
}

/** A SPARQL SELECT over one map graph (values never go into the query text: the graph is a protocol parameter). */
export async function sparqlSelect(query, defaultGraph) {
  const params = new URLSearchParams({ query });
  if (defaultGraph) params.set("default-graph-uri", defaultGraph);
  const data = await send("GET", `/sparql?${params}`, undefined, false, "application/sparql-results+json");
  return data.results.bindings.map((row) => Object.fromEntries(Object.entries(row).map(([k, v]) => [k, v.value])));
}
