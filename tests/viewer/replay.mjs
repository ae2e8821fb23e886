// Drives headless Chromium through `roomtour view TRACE` (see run.sh): moves the time slider
// and checks that the active state, the progress, the rooms and the dirt on the map are what
// the trace says at that time (EXPECT, from expect.py, computed without the viewer's code).
// Env: VIEWER_URL, EXPECT (JSON path), SHOT (PNG path), CHROMIUM.
import { chromium } from "playwright-core";
import { readFileSync } from "node:fs";

const url = process.env.VIEWER_URL;
const want = JSON.parse(readFileSync(process.env.EXPECT, "utf8"));
const n = want.times.length;
let passed = 0;

function fail(msg) {
  console.error(`viewer test: FAIL: ${msg}`);
  process.exit(1);
}
const check = (name, ok, detail) => {
  console.log(`viewer test: ${ok ? "ok  " : "FAIL"} ${name}${detail ? ` (${detail})` : ""}`);
  if (!ok) fail(name);
  passed++;
};
// The last event at or before t (as the server seeks). The range input keeps only about 12
// significant digits of the event time the page sets it to: allow for that.
function indexAt(t) {
  t += Math.abs(t) * 1e-11 + 1e-9;
  let lo = 0, hi = n;
  while (lo < hi) { const mid = (lo + hi) >> 1; if (want.times[mid] <= t) lo = mid + 1; else hi = mid; }
  return Math.max(lo - 1, 0);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1600, height: 1000 }, deviceScaleFactor: 1 });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  await page.goto(url, { waitUntil: "domcontentloaded" });
  const slider = page.locator("#slider");
  const label = page.locator("#replay-time");
  await page.waitForFunction(() => /event 1\//.test(document.getElementById("replay-time").textContent));

  const info = await page.evaluate(async () => (await fetch("/api/info")).json());
  const map = await page.evaluate(async () => (await fetch("/api/map")).json());
  check("the trace alone gives the graph and the map", want.structure && want.grid && info.structure && info.structure.name === want.mission && map.grid !== null && map.labels !== null
    && (await page.locator("#graph rect.state").count()) > 5,
    `mission ${info.name}, ${await page.locator("#graph rect.state").count()} states drawn, grid ${map.grid && map.grid.width}x${map.grid && map.grid.height}`);

  // The walls are drawn: the canvas holds the occupancy grid's occupied cells.
  await page.waitForFunction(() => document.getElementById("map-canvas").width > 1);
  const walls = await page.evaluate(() => {
    const c = document.getElementById("map-canvas");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let dark = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 80 && d[i + 1] < 80 && d[i + 2] < 90) dark++;
    return { dark, cells: c.width * c.height };
  });
  check("the map canvas shows the walls", walls.dark > walls.cells * 0.01, `${walls.dark} of ${walls.cells} cells drawn as walls`);

  // What the page shows now, once it shows event `index`.
  async function shown(index) {
    try {
      await page.waitForFunction((i) => document.getElementById("replay-time").textContent.includes(`event ${i + 1}/`), index, { timeout: 10000 });
    } catch (e) {
      fail(`the page did not show event ${index + 1} (it shows "${await label.textContent()}", slider at ${await slider.inputValue()})`);
    }
    return page.evaluate(() => ({
      active: document.querySelector('[data-testid="active-state"]').textContent.trim(),
      progress: document.querySelector('[data-testid="progress"]').textContent.trim(),
      rooms: document.querySelectorAll('[data-testid="room"]').length,
      dirt: document.querySelectorAll('[data-testid="dirt"]').length,
      label: document.getElementById("replay-time").textContent,
    }));
  }
  function compare(what, i, got) {
    const exp = { active: want.leaf[i], progress: `${want.done[i]}/${want.total[i]}`, rooms: want.rooms[i], dirt: want.dirt[i] };
    const ok = got.active === exp.active && got.progress === exp.progress && got.rooms === exp.rooms && got.dirt === exp.dirt;
    check(`${what}: event ${i + 1} at ${want.times[i].toFixed(1)} s`, ok,
      ok ? `${got.active}, progress ${got.progress}, ${got.rooms} rooms, ${got.dirt} dirt`
        : `page ${JSON.stringify(got)} but the trace says ${JSON.stringify(exp)}`);
  }

  // Slider set to times between two events (so rounding cannot pick the neighbour), in an
  // order that goes forward and back.
  const picks = [0.5, 0.02, 0.3, 0.97, 0.12, 0.75, 1.0, 0.0];
  const states = new Set();
  for (const frac of picks) {
    let i = Math.min(n - 1, Math.floor(frac * (n - 1)));
    while (i < n - 1 && want.times[i + 1] === want.times[i]) i++;
    const t = i < n - 1 ? (want.times[i] + want.times[i + 1]) / 2 : want.times[i] + 1;
    await slider.fill(String(t));
    const got = await shown(i);
    compare(`slider to ${frac * 100}%`, i, got);
    states.add(got.active);
  }
  // Every state the trace shows for a while (a time of its own, between two events).
  const firstAt = new Map();
  for (let i = 0; i < n - 1; i++) {
    if (!firstAt.has(want.leaf[i]) && want.times[i + 1] > want.times[i]) firstAt.set(want.leaf[i], i);
  }
  for (const [leaf, i] of firstAt) {
    await slider.fill(String((want.times[i] + want.times[i + 1]) / 2));
    const got = await shown(i);
    compare(`slider to where ${leaf.split("/").pop()} is active`, i, got);
    states.add(got.active);
  }
  check("the slider went through different states", states.size >= 4, `${states.size}: ${[...states].join(", ")}`);

  // As a user: click on the slider's track, then step it with the keyboard.
  const box = await slider.boundingBox();
  await page.mouse.click(box.x + box.width * 0.4, box.y + box.height / 2);
  await page.waitForTimeout(300);
  let t = Number(await slider.inputValue());
  compare("click on the track", indexAt(t), await shown(indexAt(t)));
  await slider.press("End");
  compare("End key", n - 1, await shown(n - 1));
  await slider.press("Home");
  compare("Home key", indexAt(0), await shown(indexAt(0)));

  // Play at 500×: the time moves on and the page follows the trace.
  await page.selectOption("#speed", "500");
  await page.click("#play");
  await page.waitForTimeout(1500);
  await page.click("#play");
  await page.waitForTimeout(400);
  t = Number(await slider.inputValue());
  check("Play moves the time on at the speed chosen", t > 300, `at ${t.toFixed(1)} s after 1.5 s at 500×`);
  compare("after Play", indexAt(t), await shown(indexAt(t)));

  await slider.fill(String(want.times[Math.floor(n * 0.8)]));
  await page.waitForTimeout(500);
  if (process.env.SHOT) {
    await page.screenshot({ path: process.env.SHOT });
    console.log(`viewer test: screenshot ${process.env.SHOT}`);
  }
  check("no script errors on the replay page", errors.length === 0, errors.slice(0, 3).join(" | "));
  console.log(`viewer test: replay: ${passed} checks passed`);
} finally {
  await browser.close();
}
