// What the browser tests run against: the built `isac-planner serve` on
// 127.0.0.1:0 with a fresh data directory and one vehicle, the fake
// autopilot (sitl/fake_autopilot.py) homed at the scenario's start, and
// Debian's chromium driven by playwright-core (never its own browser).
// The start lines are the contract's: `LISTENING http://HOST:PORT` from
// serve (the token in DATA/token), `READY PORT` from the fake.

import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { createInterface } from 'node:readline';
import { chromium } from '../../web/node_modules/playwright-core/index.mjs';
import { toWgs84 } from '../../web/page/geo.js';

export const ROOT = resolve(import.meta.dirname, '../..');
export const OUT = process.env.BROWSER_TEST_OUT || join(ROOT, 'target/browser-test-output');
const BIN = process.env.ISAC_BIN || join(ROOT, 'target/debug/isac-planner');
const PYTHON = process.env.SITL_PYTHON || join(ROOT, 'sitl/.venv/bin/python');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

/** Starts `cmd` and resolves with the child and its first stdout line. */
function firstLine(cmd, args, what) {
  return new Promise((ok, fail) => {
    const child = spawn(cmd, args, { stdio: ['ignore', 'pipe', 'inherit'], env: { ...process.env, OPENBLAS_NUM_THREADS: '1', RUST_LOG: 'warn' } });
    const timer = setTimeout(() => fail(new Error(`${what} printed no start line within 30 s`)), 30000);
    child.on('error', fail);
    child.on('exit', (code) => fail(new Error(`${what} exited (${code}) before its start line`)));
    createInterface({ input: child.stdout }).once('line', (line) => {
      clearTimeout(timer);
      ok({ child, line });
    });
  });
}

/** A number of `[section]` `key` in a scenario TOML (flat lookup, enough for the bundled files). */
export function tomlNumber(text, section, key) {
  const part = text.split(/^\[/m).find((s) => s.startsWith(`${section}]`));
  const m = part && new RegExp(`^${key}\\s*=\\s*([-0-9.e+]+)`, 'm').exec(part);
  if (!m) throw new Error(`no ${section}.${key}`);
  return Number(m[1]);
}

/** `[mission].start` of a scenario TOML. */
function tomlStart(text) {
  const m = /^start\s*=\s*\[\s*([-0-9.e+]+)\s*,\s*([-0-9.e+]+)\s*\]/m.exec(text);
  return [Number(m[1]), Number(m[2])];
}

/** serve + fake autopilot for `scenario` (its origin and start home the fake). */
export async function startStack(scenario) {
  const text = readFileSync(scenario, 'utf8');
  const origin = {
    lat_deg: tomlNumber(text, 'origin', 'lat_deg'),
    lon_deg: tomlNumber(text, 'origin', 'lon_deg'),
    alt_amsl_m: tomlNumber(text, 'origin', 'alt_amsl_m'),
  };
  const [lat, lon] = toWgs84(origin, ...tomlStart(text));
  const data = mkdtempSync(join(tmpdir(), 'isac-browser-'));
  const fake = await firstLine(PYTHON, [
    join(ROOT, 'sitl/fake_autopilot.py'), '--listen', 'udpin:127.0.0.1:0', '--flavor', 'ardupilot',
    '--speedup', '4', '--home', `${lat.toFixed(8)},${lon.toFixed(8)},${origin.alt_amsl_m}`,
    '--exit-after', '600', '--log', join(data, 'fake.log'),
  ], 'the fake autopilot');
  const port = Number(/^READY (\d+)/.exec(fake.line)[1]);
  const serve = await firstLine(BIN, [
    'serve', '--listen', '127.0.0.1:0', '--data', data, '--vehicle', `fake=udpout:127.0.0.1:${port}`, '--workers', '2',
  ], 'isac-planner serve');
  const base = /^LISTENING (http:\/\/\S+)$/.exec(serve.line)[1];
  const token = readFileSync(join(data, 'token'), 'utf8').trim();
  const browser = await chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--no-first-run', '--disable-quic'],
  });
  const api = async (path) => {
    const r = await fetch(base + path, { headers: { Authorization: `Bearer ${token}` } });
    if (!r.ok) throw new Error(`${path}: HTTP ${r.status} ${await r.text()}`);
    return r.json();
  };
  // SIGTERM, and SIGKILL for a process still there after 5 s.
  const end = (c) => new Promise((ok) => {
    c.removeAllListeners('exit');
    if (c.exitCode !== null || c.signalCode !== null) return ok();
    const t = setTimeout(() => c.kill('SIGKILL'), 5000);
    c.once('exit', () => {
      clearTimeout(t);
      ok();
    });
    c.kill('SIGTERM');
  });
  const stop = async () => {
    await browser.close().catch(() => {});
    await Promise.all([end(serve.child), end(fake.child)]);
    if (process.env.BROWSER_TEST_KEEP) console.log(`kept ${data} (the fake's log, serve's store)`);
    else rmSync(data, { recursive: true, force: true });
  };
  return { base, token, browser, api, stop, origin, text };
}

/**
 * A page at 1280x800 that records every console error, page error and any
 * request to an origin other than the service's (none may leave).
 */
export async function openPage(stack) {
  const page = await stack.browser.newPage({ viewport: { width: 1280, height: 800 } });
  const problems = [];
  page.on('console', (m) => {
    if (m.type() === 'error') problems.push(`console: ${m.text()}`);
  });
  page.on('response', (r) => {
    if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`);
  });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('request', (r) => {
    const u = r.url();
    if (!u.startsWith(stack.base + '/') && !u.startsWith('data:') && !u.startsWith('blob:')) problems.push(`request left the service: ${u}`);
  });
  await page.goto(`${stack.base}/?token=${stack.token}`);
  await page.waitForSelector('body[data-ready="1"]');
  return { page, problems };
}

/** Loads a scenario file through the page's file input. */
export async function loadScenario(page, file, name) {
  await page.setInputFiles('#file', file);
  await page.waitForFunction((n) => document.getElementById('scenario-name').textContent.startsWith(n), name);
}

/** Clicks Plan and waits for the plan on the map; its job id. */
export async function planAndWait(page, before = null) {
  await page.click('#plan');
  await page.waitForFunction((b) => document.body.dataset.plan && document.body.dataset.plan !== b, before, { timeout: 180000 });
  return page.evaluate(() => document.body.dataset.plan);
}

/** Distance of p from the polyline q. */
export function offPath(q, p) {
  let best = Infinity;
  for (let i = 0; i + 1 < q.length; i++) {
    const [ax, ay] = q[i], [bx, by] = q[i + 1];
    const dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
    const f = l2 > 0 ? Math.max(0, Math.min(1, ((p[0] - ax) * dx + (p[1] - ay) * dy) / l2)) : 0;
    best = Math.min(best, Math.hypot(ax + f * dx - p[0], ay + f * dy - p[1]));
  }
  return best;
}
