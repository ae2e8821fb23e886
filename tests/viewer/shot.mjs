// Takes a screenshot of a page (for looking at the viewer by hand): node shot.mjs URL OUT.png [W H]
import { chromium } from "playwright-core";
const [url, out, w, h] = process.argv.slice(2);
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true, args: ["--no-sandbox", "--disable-gpu"] });
const page = await browser.newPage({ viewport: { width: Number(w || 1600), height: Number(h || 1000) } });
page.on("pageerror", (e) => console.error("pageerror", String(e)));
await page.goto(url);
await page.waitForTimeout(Number(process.env.WAIT_MS || 2500));
await page.screenshot({ path: out, fullPage: process.env.FULL === "1" });
await browser.close();
