// The coordinator's API with the user token. The token lives in this tab's
// sessionStorage only: never in a URL, never logged.

const KEY = "smectite.userToken";

export function token() {
  return sessionStorage.getItem(KEY);
}

export function setToken(t) {
  sessionStorage.setItem(KEY, t);
}

export function forgetToken() {
  sessionStorage.removeItem(KEY);
}

/// A refused token (401/403): the page drops it and asks again.
export class AuthError extends Error {}

/// An error answer of the API, with its status and `{"error": ...}` text.
export class ApiError extends Error {
  constructor(status, message) {
    super(message);
    this.status = status;
  }
}

async function request(method, path, body, accept) {
  const headers = { Accept: accept || "application/json" };
  const t = token();
  if (t) headers.Authorization = `Bearer ${t}`;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  const r = await fetch(path, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
    cache: "no-store",
    credentials: "omit",
  });
  if (r.status === 401 || r.status === 403) {
    const e = await r.json().catch(() => ({}));
    throw new AuthError(e.error || `the token was refused (${r.status})`);
  }
  if (!r.ok) {
    const e = await r.json().catch(() => ({}));
    throw new ApiError(r.status, e.error || `${method} ${path}: ${r.status}`);
  }
  return r;
}

/// GET JSON.
export async function get(path) {
  return (await request("GET", path)).json();
}

/// GET JSON, or `null` on a 404 (a posterior not there yet, a job without a curve).
export async function getOrNull(path) {
  try {
    return await get(path);
  } catch (e) {
    if (e instanceof ApiError && e.status === 404) return null;
    throw e;
  }
}

/// GET a text body (a CSV).
export async function getText(path, accept) {
  return (await request("GET", path, undefined, accept)).text();
}

/// POST JSON, returning the JSON answer.
export async function post(path, body) {
  return (await request("POST", path, body === undefined ? {} : body)).json();
}

/// `/healthz`, which needs no token.
export async function health() {
  const r = await fetch("/healthz", { cache: "no-store", credentials: "omit" });
  return r.ok ? (await r.json()).status : `error ${r.status}`;
}
