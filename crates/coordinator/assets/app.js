// The page: sign-in, the hash router (#/campaigns, #/campaign/{id},
// #/job/{id}, #/workers) and the poll that keeps the current view live.

import { token, setToken, forgetToken, get, health, AuthError } from "./api.js";
import { campaignsView, workersView } from "./lists.js";
import { campaignView } from "./campaign.js";
import { jobView } from "./job.js";

/// Seconds between refreshes of the current view.
const POLL_MS = 2000;

const $ = (id) => document.getElementById(id);
let refresh = null; // the current view's update
let route = null;
let timer = null;

function showError(msg) {
  $("error").textContent = msg;
  $("error").hidden = !msg;
}

function showLogin(msg) {
  forgetToken();
  refresh = null;
  route = null;
  $("view").replaceChildren();
  $("login").hidden = false;
  $("logout").hidden = true;
  showError(msg || "");
  $("token").focus();
}

function mount() {
  const hash = location.hash || "#/campaigns";
  const view = $("view");
  let m;
  if ((m = hash.match(/^#\/campaign\/(\d+)$/))) refresh = campaignView(view, Number(m[1]));
  else if ((m = hash.match(/^#\/job\/(\d+)$/))) refresh = jobView(view, Number(m[1]));
  else if (hash === "#/workers") refresh = workersView(view);
  else refresh = campaignsView(view);
  route = hash;
  for (const [id, prefix] of [["nav-campaigns", "#/campaign"], ["nav-workers", "#/workers"]]) {
    $(id).toggleAttribute("aria-current", hash.startsWith(prefix) || (id === "nav-campaigns" && hash.startsWith("#/job")));
  }
}

let busy = false; // one refresh at a time
let again = false; // asked for while busy

async function tick() {
  if (busy) {
    again = true;
    return;
  }
  busy = true;
  clearTimeout(timer);
  try {
    await refreshAll();
  } finally {
    busy = false;
  }
  if (again) {
    again = false;
    tick();
    return;
  }
  timer = setTimeout(tick, POLL_MS);
}

async function refreshAll() {
  try {
    const h = await health();
    $("health").textContent = `coordinator: ${h}`;
    $("health").className = h === "ok" ? "health ok" : "health bad";
  } catch (e) {
    $("health").textContent = "coordinator: unreachable";
    $("health").className = "health bad";
  }
  if (token()) {
    try {
      if (route !== (location.hash || "#/campaigns")) mount();
      await refresh();
      showError("");
      $("updated").textContent = `updated ${new Date().toLocaleTimeString()}`;
    } catch (e) {
      if (e instanceof AuthError) showLogin(`The token was refused: ${e.message}. Enter the user token.`);
      else showError(e.message);
    }
  }
}

async function signIn(ev) {
  ev.preventDefault();
  const t = $("token").value.trim();
  $("token").value = "";
  if (!t) return;
  setToken(t);
  try {
    await get("/api/v1/campaigns");
  } catch (e) {
    showLogin(e instanceof AuthError ? `The token was refused: ${e.message}.` : e.message);
    return;
  }
  $("login").hidden = true;
  $("logout").hidden = false;
  showError("");
  route = null;
  tick();
}

window.addEventListener("DOMContentLoaded", () => {
  $("login-form").addEventListener("submit", signIn);
  $("logout").addEventListener("click", () => showLogin(""));
  window.addEventListener("hashchange", () => {
    route = null;
    tick();
  });
  if (token()) {
    $("login").hidden = true;
    $("logout").hidden = false;
  } else showLogin("");
  tick();
});
