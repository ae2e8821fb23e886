// Drives headless Chromium through the live viewer of a running mission (see run.sh).
// Env: VIEWER_URL, VIEWER_TOKEN, SHOT (PNG path), RESULT (JSON path), CHROMIUM.
// Checks: the active state changes over time; the map shows the rooms; preempt without the
// token is refused (the mission goes on); with it, Cancel state routes the mission to its
// clean-up (AFTER_CANCEL) and Stop (preempt) stops it.
import { chromium } from "playwright-core";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const url = process.env.VIEWER_URL;
const token = process.env.VIEWER_TOKEN;
const shot = process.env.SHOT;
const resultPath = process.env.RESULT;
const deadline = Date.now() + Number(process.env.BUDGET_S || 120) * 1000;

function fail(msg) {
  console.error(`viewer test: FAIL: ${msg}`);
  process.exit(1);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const profile = mkdtempSync(join(tmpdir(), "roomtour-chromium-"));
// A fresh profile of our own (playwright passes it as --user-data-dir).
const browser = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  viewport: { width: 1600, height: 1000 },
  deviceScaleFactor: 1,
  args: [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
  ],
});
const result = { checks: [] };
const check = (name, ok, detail) => {
  result.checks.push({ name, ok, detail });
  console.log(`viewer test: ${ok ? "ok  " : "FAIL"} ${name}${detail ? ` (${detail})` : ""}`);
  if (!ok) { writeFileSync(resultPath, JSON.stringify(result, null, 2)); fail(name); }
};

try {
  const page = browser.pages()[0] || (await browser.newPage());
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  // The refused control requests below log their 401/403 as console errors: expected.
  page.on("console", (m) => {
    if (m.type() === "error" && !/status of 40[13]/.test(m.text())) errors.push(m.text());
  });
  await page.goto(url, { waitUntil: "domcontentloaded" });

  const active = page.getByTestId("active-state");
  const progress = page.getByTestId("progress");

  // The active state changes over time: at least three changes seen (sampling every 100 ms).
  const seen = new Set();
  let changes = 0;
  let last = null;
  const watchUntil = Math.min(deadline, Date.now() + 60000);
  while (Date.now() < watchUntil && changes < 3) {
    const text = (await active.textContent()).trim();
    if (text && text !== "—") {
      seen.add(text);
      if (last !== null && text !== last) changes++;
      last = text;
    }
    await sleep(100);
  }
  check("active state changes over time", changes >= 3 && seen.size >= 2, `${changes} changes: ${[...seen].slice(0, 6).join(", ")}`);
  result.active_states = [...seen];

  // The map shows the rooms once map analysis has run.
  let rooms = 0;
  let total = 0;
  for (;;) {
    rooms = await page.locator('[data-testid="room"]').count();
    total = Number((await progress.textContent()).split("/")[1]);
    if ((rooms > 0 && total > 0) || Date.now() > deadline) break;
    await sleep(250);
  }
  const ids = await page.locator('[data-testid="room"]').evaluateAll((els) => els.map((e) => Number(e.dataset.roomId)));
  check("map shows one element per room", rooms > 0 && rooms === total && new Set(ids).size === rooms, `${rooms} rooms, progress total ${total}`);
  result.rooms_on_page = rooms;
  result.room_ids = ids.sort((a, b) => a - b);
  const canvasPainted = await page.evaluate(() => {
    const c = document.getElementById("map-canvas");
    return c.width > 1 && c.height > 1;
  });
  check("map canvas painted", canvasPainted);

  // Let the robot get going before the picture: two rooms done, or 25 s. Meanwhile the unseen
  // floor overlay of the room being inspected shows, and shrinks as the camera sees more.
  const unseen = page.getByTestId("unseen");
  const firstUnseen = new Map(); // room → unseen cells when first shown
  let shrunk = null;
  const pictureBy = Math.min(deadline, Date.now() + 25000);
  while (Date.now() < pictureBy) {
    const u = await unseen.evaluate((el) => ({
      room: el.dataset.room, cells: Number(el.dataset.unseenCells || 0), d: (el.getAttribute("d") || "").length,
    }));
    if (u.room && u.cells > 0 && u.d > 0) {
      if (!firstUnseen.has(u.room)) firstUnseen.set(u.room, u.cells);
      else if (u.cells < firstUnseen.get(u.room) && !shrunk) shrunk = { room: u.room, from: firstUnseen.get(u.room), to: u.cells };
    }
    const [done] = (await progress.textContent()).split("/").map(Number);
    if (done >= 2 && shrunk && u.d > 0) break;
    await sleep(200);
  }
  check("unseen floor shows and shrinks while a room is inspected", shrunk !== null,
    shrunk ? `room ${shrunk.room}: ${shrunk.from} → ${shrunk.to} unseen cells` : `first sightings ${JSON.stringify([...firstUnseen])}`);
  result.progress_at_screenshot = (await progress.textContent()).trim();
  await page.screenshot({ path: shot, fullPage: false });
  console.log(`viewer test: screenshot ${shot} at progress ${result.progress_at_screenshot}`);

  // Preempt without the token: refused, and the mission goes on.
  await page.fill("#token", "");
  await page.click("#preempt");
  await page.waitForFunction(() => document.getElementById("control-msg").textContent.length > 0);
  const refusedMsg = await page.textContent("#control-msg");
  const wrong = await page.evaluate(async () => (await fetch("/api/control/preempt", { method: "POST", headers: { Authorization: "Bearer not-the-token" } })).status);
  const missing = await page.evaluate(async () => (await fetch("/api/control/preempt", { method: "POST" })).status);
  check("preempt without the token is refused", refusedMsg.includes("token needed") && missing === 401 && wrong === 403, `button: "${refusedMsg}", no token ${missing}, wrong token ${wrong}`);
  const before = await page.evaluate(async () => (await (await fetch("/api/status")).json()).seq);
  await sleep(1500);
  const after = await page.evaluate(async () => (await (await fetch("/api/status")).json()));
  check("mission still running after refused preempts", after.phase === "running" && after.seq > before, `phase ${after.phase}, events ${before} → ${after.seq}`);

  // Cancel state with the token: the cancelled state's machine follows its `preempted`
  // transition, which this mission leads to AFTER_CANCEL (the room loop again).
  await page.fill("#token", token);
  await page.click("#cancel");
  await page.waitForFunction(() => document.getElementById("control-msg").textContent === "cancel sent", null, { timeout: 5000 });
  await page.waitForFunction(() => document.getElementById("active-state").textContent.includes("AFTER_CANCEL"), null, { timeout: 20000 });
  const routed = await page.evaluate(async () => (await (await fetch("/api/status")).json()));
  check("cancel state routes the mission through its preempted transition", routed.phase === "running" && (routed.active_leaf || "").includes("AFTER_CANCEL"), `phase ${routed.phase}, active ${routed.active_leaf}`);

  // Stop (preempt) with the token: the mission stops.
  await page.click("#preempt");
  await page.waitForFunction(() => document.getElementById("control-msg").textContent === "preempt sent", null, { timeout: 5000 });
  await page.waitForFunction(() => {
    const p = document.getElementById("phase").textContent;
    return p.includes("preempted") || document.body.classList.contains("ended");
  }, null, { timeout: 20000 });
  const phase = (await page.textContent("#phase")).trim();
  check("preempt with the token stops the mission", phase.includes("preempted"), `phase "${phase}"`);
  // What the viewer could not deliver is shown, not hidden.
  const counters = (await page.textContent("#counters")).trim();
  check("dropped frames and lost events are shown", /events lost \d+ · frames dropped \d+ · browsers \d+/.test(counters), counters);
  check("no script errors on the page", errors.length === 0, errors.slice(0, 3).join(" | "));
} finally {
  writeFileSync(resultPath, JSON.stringify(result, null, 2));
  await browser.close();
  rmSync(profile, { recursive: true, force: true });
}
