// The page of `isac-planner serve` in a real browser (issue 17's "Done
// when"): paper-fig3 loaded through the file input, planned, checked in the
// DOM against the API's plan.json, uploaded to the fake autopilot and flown;
// and a target dragged 50 m on the map and replanned. Run by
// scripts/browser-test.sh (node --test).

import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { OUT, ROOT, loadScenario, offPath, openPage, planAndWait, startStack, tomlNumber } from './harness.mjs';

const FIG3 = join(ROOT, 'missions/paper-fig3.toml');
let stack;

before(async () => {
  mkdirSync(OUT, { recursive: true });
  stack = await startStack(FIG3);
});

after(async () => {
  if (stack) await stack.stop();
});

const vertices = (plan) => [...plan.slots.map((s) => s.position), plan.end];

test('paper-fig3: planned on the page as the API has it, uploaded, flown along the path', { timeout: 300000 }, async () => {
  const { page, problems } = await openPage(stack);
  // The token left the address bar once the cookie was set.
  assert.equal(new URL(page.url()).search, '');
  await loadScenario(page, FIG3, 'paper-fig3');
  const id = await planAndWait(page);
  assert.match(page.url(), new RegExp(`#plan=${id}$`));
  const plan = await stack.api(`/v1/plans/${id}/plan.json`);
  const job = await stack.api(`/v1/plans/${id}`);
  const n = tomlNumber(stack.text, 'mission', 'duration_s') / tomlNumber(stack.text, 'mission', 'slot_s');
  assert.equal(n, 55);
  assert.equal(plan.slots.length, n);

  // The trajectory: one element with N + 1 vertices, N speed-coloured segments.
  const traj = page.locator('[data-testid="trajectory"]');
  assert.equal(await traj.count(), 1);
  assert.equal(await traj.getAttribute('data-vertices'), String(n + 1));
  assert.equal(await traj.locator('path').count(), n);
  const colours = new Set(await traj.locator('path').evaluateAll((ps) => ps.map((p) => p.getAttribute('stroke'))));
  assert.ok(colours.size > 3, `coloured by speed: ${colours.size} colours`);

  // One hover marker per sensing slot, where plan.json has the slot.
  const sensing = plan.targets.flatMap((t) => t.sensing_slots.map((s) => ({ t: t.name, s })));
  assert.ok(sensing.length >= 2);
  const hovers = await page.locator('[data-testid="hover-marker"]').evaluateAll((es) =>
    es.map((e) => ({ t: e.dataset.target, s: Number(e.dataset.slot), e: Number(e.dataset.east), n: Number(e.dataset.north) })));
  assert.equal(hovers.length, sensing.length);
  for (const h of hovers) {
    assert.ok(sensing.some((x) => x.t === h.t && x.s === h.s), `hover ${h.t}@${h.s} is a sensing slot`);
    assert.deepEqual([h.e, h.n], plan.slots[h.s - 1].position);
  }

  // The summary's average power is the API's.
  const ap = page.locator('[data-testid="average-power"]');
  assert.equal(await ap.textContent(), job.average_power_w.toFixed(3));
  assert.equal(Number(await ap.getAttribute('data-value')), job.average_power_w);
  assert.equal(job.average_power_w, plan.average_power_w);
  assert.equal(await page.locator('[data-testid="lower-bound"]').textContent(), plan.lower_bound_w.toFixed(3));

  // The download links answer with the page's cookie.
  const links = await page.locator('#downloads a').evaluateAll((as) => as.map((a) => a.getAttribute('href')));
  assert.equal(links.length, 4);
  for (const href of links) {
    const r = await page.request.get(stack.base + href);
    assert.equal(r.status(), 200, href);
  }
  assert.equal(await page.locator('#items-list li').count(), (await stack.api(`/v1/plans/${id}/mission.json`)).items.length);

  await page.screenshot({ path: join(OUT, 'page-1280x800.png') });
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  await page.screenshot({ path: join(OUT, 'page-390x844.png') });
  await page.screenshot({ path: join(OUT, 'page-390x844-full.png'), fullPage: true });
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(overflow <= 390, `no sideways scrolling at 390 px (${overflow} px wide)`);
  await page.setViewportSize({ width: 1280, height: 800 });

  // Upload (confirmed in the dialog), start, and watch the vehicle fly.
  await page.waitForFunction(() => !document.getElementById('upload').disabled, null, { timeout: 30000 });
  await page.click('#upload');
  await page.waitForSelector('#confirm-upload[open]');
  await page.click('#confirm-yes');
  await page.waitForSelector('#upload-bar[data-state="verified"]', { timeout: 60000 });
  await page.waitForFunction(() => !document.getElementById('start').disabled);
  await page.click('#start');
  const q = vertices(plan);
  const seen = [];
  const deadline = Date.now() + 90000;
  while (Date.now() < deadline) {
    const v = page.locator('[data-testid="vehicle"]');
    if ((await v.count()) === 1) {
      const p = [Number(await v.getAttribute('data-east')), Number(await v.getAttribute('data-north'))];
      if (!seen.length || Math.hypot(p[0] - seen.at(-1)[0], p[1] - seen.at(-1)[1]) > 0.5) seen.push(p);
      const far = seen.filter((s) => Math.hypot(s[0] - q[0][0], s[1] - q[0][1]) > 30);
      if (far.length >= 5 && Math.hypot(p[0] - q[0][0], p[1] - q[0][1]) > 150) break;
    }
    await page.waitForTimeout(250);
  }
  const moved = seen.filter((s) => Math.hypot(s[0] - q[0][0], s[1] - q[0][1]) > 30);
  assert.ok(moved.length >= 5, `the vehicle marker moved away from the start: ${JSON.stringify(seen)}`);
  // Along the planned path: every sample within 30 m of it, nine in ten
  // within 12 m (once in seven runs on a loaded machine one sample of the
  // fake's flight was 16 m off, near the start).
  const off = seen.map((p) => offPath(q, p));
  const detail = `samples ${JSON.stringify(seen)}, off the path ${off.map((d) => d.toFixed(1)).join(' ')} m`;
  assert.ok(off.every((d) => d < 30), detail);
  assert.ok(off.filter((d) => d < 12).length >= 0.9 * off.length, detail);
  assert.match(await page.locator('[data-testid="schedule"]').textContent(), /(ahead of|behind) the slot schedule/);
  await page.screenshot({ path: join(OUT, 'page-flying-1280x800.png') });
  assert.deepEqual(problems, []);
  await page.close();

  // `/?token=TOKEN#plan=ID` opens the job: its scenario and plan on the map.
  const again = await stack.browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  again.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  await again.goto(`${stack.base}/?token=${stack.token}#plan=${id}`);
  await again.waitForFunction((i) => document.body.dataset.plan === i, id, { timeout: 30000 });
  assert.equal(await again.locator('[data-testid="trajectory"]').getAttribute('data-vertices'), String(n + 1));
  assert.equal(await again.locator('[data-testid="average-power"]').textContent(), job.average_power_w.toFixed(3));
  assert.equal(await again.locator('[data-testid="target"]').count(), plan.targets.length);
  assert.deepEqual(errors, []);
  await again.close();
});

test('a target dragged 50 m on the map: the replanned hover marker follows it', { timeout: 300000 }, async () => {
  const { page, problems } = await openPage(stack);
  await loadScenario(page, FIG3, 'paper-fig3');
  const first = await planAndWait(page);
  const before = await stack.api(`/v1/plans/${first}/plan.json`);
  const t1 = page.locator('[data-testid="target"][data-name="t1"]');
  const [e0, n0] = [Number(await t1.getAttribute('data-east')), Number(await t1.getAttribute('data-north'))];
  assert.deepEqual([e0, n0], [150, 150]);
  const hoverOf = async () => page.locator('[data-testid="hover-marker"][data-target="t1"]').evaluateAll((es) =>
    es.map((e) => [Number(e.dataset.east), Number(e.dataset.north)]));
  for (const h of await hoverOf()) assert.ok(Math.hypot(h[0] - e0, h[1] - n0) <= 5 + 1e-6);

  // Drag 50 m east: the map's scale is on #map as data-px-per-m.
  const px = Number(await page.locator('#map').getAttribute('data-px-per-m'));
  assert.ok(px > 0.2, `map scale ${px} px/m`);
  const box = await t1.boundingBox();
  const [x, y] = [box.x + box.width / 2, box.y + box.height / 2];
  await page.mouse.move(x, y);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) await page.mouse.move(x + (50 * px * i) / 10, y);
  await page.mouse.up();
  await page.waitForFunction(() => Number(document.querySelector('[data-testid="target"][data-name="t1"]').dataset.east) !== 150);
  const [e1, n1] = [Number(await t1.getAttribute('data-east')), Number(await t1.getAttribute('data-north'))];
  assert.ok(Math.abs(e1 - e0 - 50) <= 1 / px + 0.1, `dragged ${e1 - e0} m east`);
  assert.ok(Math.abs(n1 - n0) <= 1 / px + 0.1, `and ${n1 - n0} m north`);

  const second = await planAndWait(page, first);
  assert.notEqual(second, first);
  const { scenario } = await stack.api(`/v1/plans/${second}/scenario`);
  assert.deepEqual(scenario.targets.find((t) => t.name === 't1').position, [e1, n1]);
  const plan = await stack.api(`/v1/plans/${second}/plan.json`);
  const hs = await hoverOf();
  assert.equal(hs.length, plan.targets.find((t) => t.name === 't1').sensing_slots.length);
  assert.ok(hs.length >= 1);
  for (const h of hs) {
    assert.ok(Math.hypot(h[0] - e1, h[1] - n1) <= 5 + 1e-6, `hover ${h} within 5 m of the moved target`);
    assert.ok(Math.hypot(h[0] - e0, h[1] - n0) > 40, `hover ${h} left the old place`);
  }
  assert.notEqual(plan.average_power_w, before.average_power_w);

  // A second scheme on the same map.
  await page.selectOption('#compare-scheme', 'baseline2');
  await page.click('#compare');
  const cmp = page.locator('[data-testid="trajectory-compare"]');
  await cmp.waitFor({ state: 'attached', timeout: 120000 });
  assert.equal(await cmp.getAttribute('data-vertices'), String(plan.slots.length + 1));
  assert.equal(await cmp.getAttribute('data-scheme'), 'baseline2');
  await page.waitForFunction(() => document.querySelectorAll('#compare-table tbody tr').length === 2);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a long job shows its progress and is cancelled from the page', { timeout: 120000 }, async () => {
  const { page, problems } = await openPage(stack);
  await loadScenario(page, join(ROOT, 'missions/scale-n300.toml'), 'scale-n300');
  await page.click('#plan');
  await page.waitForFunction(() => /lower_bound|initial_point|search|p2|p4|alternation/.test(document.getElementById('job-phase').textContent), null, { timeout: 60000 });
  assert.ok(Number(await page.locator('#job-bar').evaluate((b) => b.value)) > 0);
  await page.click('#cancel');
  await page.waitForSelector('#job-bar[data-state="cancelled"]', { timeout: 30000 });
  assert.equal(await page.locator('[data-testid="trajectory"]').count(), 0);
  assert.deepEqual(problems, []);
  await page.close();
});
