#!/usr/bin/env node
// How often Foxglove 1.48 opens a log with the 3D panel's frames but no /scene (issue 28,
// item 3; docs/viewing.md): opens LOG.mcap TRIES times in the app (headless Chromium, the
// shipped layout, a fresh browser profile each time), reads the 3D panel's body-blue pixels
// every 2 s for WAIT_S seconds with no seek, and prints them per try; a try whose last count
// is under 2000 has no /scene. It then plays 1.5 s and prints the count again. The pages and
// the app are tests/viewers/foxglove_check.mjs's (its npm packages and Chromium).
//
//   node tests/viewers/foxglove_open_stats.mjs LOG.mcap [TRIES=3] [WAIT_S=20]
//   EXTRA='&time=1970-01-01T00:00:00.000000000Z' node ...   (a deep link's start time)
//
// Screenshots /tmp/foxglove_open_<k>.png. Not part of any test (it measures the app).
import fs from "node:fs"; import os from "node:os"; import path from "node:path"; import { fileURLToPath } from "node:url";
const here = path.dirname(fileURLToPath(import.meta.url)); const repo = path.resolve(here, "../.."); const fox = path.join(here, "foxglove"); const nm = path.join(fox, "node_modules");
const { default: puppeteer } = await import(path.join(nm, "puppeteer-core/lib/esm/puppeteer/puppeteer-core.js"));
const { serve } = await import(path.join(fox, "server.mjs"));
const mcap = process.argv[2]; const tries = Number(process.argv[3] ?? 3); const waitS = Number(process.argv[4] ?? 20);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const { server, port } = await serve({ files: { "/": path.join(fox, "page/index.html"), "/page.js": path.join(fox, "page/page.js"), "/layout.json": path.join(repo, "docs/foxglove-layout.json"), "/log.mcap": mcap },
  dirs: { "/studio-base/": path.join(nm, "@foxglove/studio-base"), "/react/": path.join(nm, "react"), "/react-dom/": path.join(nm, "react-dom") } });
for (let k = 0; k < tries; k++) {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "fxp-"));
  const browser = await puppeteer.launch({ executablePath: "/usr/bin/chromium", headless: true, userDataDir: profile,
    args: ["--no-sandbox", "--disable-gpu", "--no-first-run", "--window-size=1600,1000"] });
  const page = await browser.newPage();
  await page.setViewport({ width: 1600, height: 1000, deviceScaleFactor: 1 });
  const logs = [];
  page.on("console", (m) => logs.push(m.text()));
  const t0 = Date.now();
  await page.goto(`http://127.0.0.1:${port}/?ds=remote-file&ds.url=${encodeURIComponent(`http://127.0.0.1:${port}/log.mcap`)}&layoutId=qcar${process.env.EXTRA ?? ''}`, { waitUntil: "load" });
  let res = [];
  for (let s = 0; s < waitS; s += 2) {
    await sleep(2000);
    const png = await page.screenshot({ encoding: "base64" });
    const n = await page.evaluate(async (png) => {
      const img = new Image(); img.src = `data:image/png;base64,${png}`; await img.decode();
      const c = document.createElement("canvas"); c.width = img.width; c.height = img.height; const g = c.getContext("2d"); g.drawImage(img, 0, 0);
      const el = document.querySelector('[data-testid="panel-mouseenter-container 3D!car"]'); if (!el) return -1;
      const r = el.getBoundingClientRect(); const d = g.getImageData(Math.round(r.left), Math.round(r.top + 135), Math.round(r.width), Math.round(r.height - 135)).data;
      let b = 0; for (let i = 0; i < d.length; i += 4) { const R = d[i], G = d[i + 1], B = d[i + 2]; if (B > 110 && B > R + 60 && B > G + 25) b++; } return b;
    }, png);
    res.push(n);
  }
  let after = "";
  if (res[res.length - 1] < 2000) {
    await page.keyboard.press("Space"); await sleep(1500); await page.keyboard.press("Space"); await sleep(1500);
    const png2 = await page.screenshot({ encoding: "base64" });
    after = " after play: " + await page.evaluate(async (png) => {
      const img = new Image(); img.src = `data:image/png;base64,${png}`; await img.decode();
      const c = document.createElement("canvas"); c.width = img.width; c.height = img.height; const g = c.getContext("2d"); g.drawImage(img, 0, 0);
      const el = document.querySelector('[data-testid="panel-mouseenter-container 3D!car"]'); const r = el.getBoundingClientRect();
      const d = g.getImageData(Math.round(r.left), Math.round(r.top + 135), Math.round(r.width), Math.round(r.height - 135)).data;
      let b = 0; for (let i = 0; i < d.length; i += 4) { const R = d[i], G = d[i + 1], B = d[i + 2]; if (B > 110 && B > R + 60 && B > G + 25) b++; } return b; }, png2);
  }
  const t = await page.$eval('[data-testid="PlaybackTime-text"] input', (i) => i.value).catch(() => "?");
  await page.screenshot({ path: `/tmp/foxglove_open_${k}.png` });
  console.log(`try ${k}: blue px every 2 s: ${res.join(" ")}; time ${t};${after} ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  
  await browser.close(); fs.rmSync(profile, { recursive: true, force: true });
}
server.close();
