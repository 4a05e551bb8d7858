#!/usr/bin/env node
// The real-viewer check for Foxglove (issue 12): opens a qcar log in the Foxglove app itself,
// with the shipped layout docs/foxglove-layout.json, in headless Chromium, and checks what a
// user would see. Run by `make test-viewers-foxglove` (part of `make test-viewers`).
//
//   node tests/viewers/foxglove_check.mjs [--scenario scenarios/kerb_strike.json | --killed | --log F]
//   (any shipped scenario: the seek goes to 3/4 of its length; --killed: a long ISO road run
//   killed with SIGKILL, then `qcar recover`ed; --log: a given log, taken as recovered)
//
// The app is @foxglove/studio-base 1.48.0's prebuilt bundle (the last app build on npm) in a
// small page (tests/viewers/foxglove/page/) with React 17; the page, the bundle, the layout and
// the log are served by tests/viewers/foxglove/server.mjs on 127.0.0.1 (Range requests) and
// opened as ?ds=remote-file&ds.url=.../log.mcap&layoutId=qcar. Checks:
//   1. the file loads: every topic of the log in the data source's topic list;
//   2. the Problems list says "No problems found";
//   3. each plot panel of the layout draws its series (pixels of each series' colour in the
//      panel, counted on a screenshot), the Log panel shows the run-start entry;
//   4. at open, the 3D panel draws the body box, the wheel and what is under it (the road
//      ahead, the plate, the course); after 2 s of play, a seek forward (3/4 of the run) and
//      back to 0.2 s: the same again, and the 3D panel's settings list the /tf frames road,
//      wheel and body;
//   5. at the end, the Log panel's last entry is the run's summary (or the kill note).
// Writes out/foxglove_<log>_open.png, _play.png, .png (after the seek back) and _end.png. Exit
// 0 when all checks pass, 1 when one fails, 0 with "SKIP:" when Chromium or the npm packages
// are missing. docs/viewing.md, *The Foxglove check*, says more.
import { spawnSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, "../..");
const fox = path.join(here, "foxglove");
const nm = path.join(fox, "node_modules");
const chromium = process.env.CHROMIUM ?? "/usr/bin/chromium";
const args = process.argv.slice(2);
const scenario = args.includes("--scenario") ? args[args.indexOf("--scenario") + 1] : "scenarios/kerb_strike.json";
// --log FILE: an existing log instead of a run, taken as a recovered one (`qcar recover`);
// --killed: a long ISO road run killed with SIGKILL once its partial log holds 4 MB, then
// recovered with `qcar recover` (the log a user gets back from a crash), and that log
const killed = args.includes("--killed");
let given = args.includes("--log") ? path.resolve(args[args.indexOf("--log") + 1]) : null;
const name = killed ? "killed" : given ? path.basename(given, ".mcap") : path.basename(scenario, ".json");
const shot = path.join(repo, "out", `foxglove_${name}.png`);

function skip(why) {
  console.log(`SKIP: foxglove check: ${why}`);
  process.exit(0);
}
if (!fs.existsSync(chromium)) skip(`no Chromium at ${chromium} (as root: apt-get install -y chromium; or set CHROMIUM)`);
for (const p of ["@foxglove/studio-base/assets/index.js", "puppeteer-core", "react/umd", "react-dom/umd"]) {
  if (!fs.existsSync(path.join(nm, p))) skip(`npm packages missing (${p}): cd tests/viewers/foxglove && npm ci`);
}
const { default: puppeteer } = await import(path.join(nm, "puppeteer-core/lib/esm/puppeteer/puppeteer-core.js"));
const { serve } = await import(path.join(fox, "server.mjs"));

const t0 = Date.now();
const elapsed = () => `${((Date.now() - t0) / 1000).toFixed(1)} s`;
const failures = [];
function check(ok, what, detail = "") {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}${detail ? `: ${detail}` : ""}`);
  if (!ok) failures.push(what);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// 1. the log
const outDir = path.join(repo, "out", "foxglove_check", name);
if (!killed) fs.mkdirSync(outDir, { recursive: true });
// QCAR_BIN: a built qcar (make test passes the one its cargo test just built, so that CI does not
// compile the whole tree again in the dev profile); otherwise `cargo run`.
const qcarArgs = ["run", scenario, "--out", outDir];
const qcarCmd = (a) => (process.env.QCAR_BIN ? [process.env.QCAR_BIN, a] : ["cargo", ["run", "-q", "-p", "qcar", "--", ...a]]);
if (killed) {
  const base = JSON.parse(fs.readFileSync(path.join(repo, "scenarios/iso_c_20ms.json"), "utf8"));
  Object.assign(base, { name: "killed", duration_s: 600 });
  base.road.length_m = 12100;
  fs.rmSync(outDir, { recursive: true, force: true });
  fs.mkdirSync(outDir, { recursive: true });
  fs.writeFileSync(path.join(outDir, "killed.json"), JSON.stringify(base));
  const { spawn } = await import("node:child_process");
  const [cmd, a] = qcarCmd(["run", "killed.json", "--out", "o"]);
  const child = spawn(cmd, a, { cwd: outDir, stdio: "ignore" });
  const partial = path.join(outDir, "o/killed.mcap.partial");
  const t0k = Date.now();
  while (!(fs.existsSync(partial) && fs.statSync(partial).size > 4e6)) {
    if (child.exitCode !== null || Date.now() - t0k > 300e3) { console.log(`FAIL no 4 MB partial log ${partial}`); process.exit(1); }
    await new Promise((r) => setTimeout(r, 50));
  }
  child.kill("SIGKILL");
  await new Promise((r) => child.on("exit", r));
  const [rc, ra] = qcarCmd(["recover", partial]);
  const rec = spawnSync(rc, ra, { cwd: repo, encoding: "utf8" });
  if (rec.status !== 0) { console.log(`FAIL qcar recover ${partial}: ${rec.stderr}`); process.exit(1); }
  console.log(rec.stdout.split("\n")[0]);
  given = path.join(outDir, "o/killed.mcap");
} else if (!given) {
  const run = process.env.QCAR_BIN
    ? spawnSync(process.env.QCAR_BIN, qcarArgs, { cwd: repo, stdio: ["ignore", "inherit", "inherit"] })
    : spawnSync("cargo", ["run", "-q", "-p", "qcar", "--", ...qcarArgs], { cwd: repo, stdio: ["ignore", "inherit", "inherit"] });
  if (run.status !== 0) { console.log(`FAIL qcar run ${scenario}`); process.exit(1); }
}
const mcap = given ?? path.join(outDir, `${name}.mcap`);
// what the log is of: a road run, an obstacle course, the EUSAMA plate, or a recovered log
const scenarioText = given || killed ? "" : JSON.stringify(JSON.parse(fs.readFileSync(path.join(repo, scenario), "utf8")));
const kind = given || killed ? "recovered" : scenarioText.includes('"obstacle') ? "course" : scenarioText.includes('"eusama"') ? "eusama" : "road";
console.log(`kind of log: ${kind}`);
console.log(`log: ${path.relative(repo, mcap)} (${elapsed()})`);

const { server, port } = await serve({
  files: {
    "/": path.join(fox, "page/index.html"),
    "/page.js": path.join(fox, "page/page.js"),
    "/layout.json": path.join(repo, "docs/foxglove-layout.json"),
    "/log.mcap": mcap,
  },
  dirs: {
    "/studio-base/": path.join(nm, "@foxglove/studio-base"),
    "/react/": path.join(nm, "react"),
    "/react-dom/": path.join(nm, "react-dom"),
  },
});
const profile = fs.mkdtempSync(path.join(os.tmpdir(), "qcar-foxglove-profile-"));
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  userDataDir: profile,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--window-size=1600,1000"],
});
let status = 1;
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1600, height: 1000, deviceScaleFactor: 1 });
  const pageErrors = [];
  page.on("pageerror", (e) => pageErrors.push(String(e)));
  const url = `http://127.0.0.1:${port}/?ds=remote-file&ds.url=${encodeURIComponent(`http://127.0.0.1:${port}/log.mcap`)}&layoutId=qcar`;
  await page.goto(url, { waitUntil: "load", timeout: 180000 });
  const text = () => page.evaluate(() => document.body.innerText);
  // Every wait polls for the condition it waits for (no fixed sleeps): `get` reads a value,
  // `ok` tests it; on timeout a FAIL names the condition and the last value seen (`show`).
  // The timeouts are generous (a slow or busy CI machine): FOXGLOVE_TIMEOUT_S scales them.
  const TIMEOUT = Number(process.env.FOXGLOVE_TIMEOUT_S ?? 60) * 1000;
  async function poll(what, get, ok, { ms = TIMEOUT, show = (v) => JSON.stringify(v) } = {}) {
    const start = Date.now();
    let last;
    for (;;) {
      last = await get();
      if (ok(last)) {
        console.log(`     (${what}: after ${((Date.now() - start) / 1000).toFixed(1)} s)`);
        return { met: true, value: last };
      }
      if (Date.now() - start > ms) break;
      await sleep(250);
    }
    check(false, `timed out after ${ms / 1000} s waiting for ${what}`, `last seen: ${String(show(last)).slice(0, 400)}`);
    return { met: false, value: last };
  }

  // 1. the file loads: the topic list holds every topic of the log, the layout's panels are there
  const topics = ["/quarter_car/state", "/damper/state", "/road", "/metrics", "/tf", "/scene", "/log"];
  // an obstacle course has /scene/course (the shipped ones: kerb_strike, speed_bump ...)
  if (kind === "course") topics.push("/scene/course");
  await poll("the topic list to hold every topic", text, (t) => topics.every((x) => t.includes(x)),
    { ms: 2 * TIMEOUT, show: (t) => `missing ${topics.filter((x) => !t.includes(x)).join(" ")}` });
  const t = await text();
  check(topics.every((x) => t.includes(x)), "file loaded: topics listed", topics.join(" "));
  check(t.includes("log.mcap"), "data source is the served log.mcap");
  const panels = ["Plot!body", "Plot!tyre", "Plot!fv", "Plot!pressures", "3D!car", "RosOut!log"];
  const present = await page.evaluate((ids) => ids.filter((id) => document.querySelector(`[data-testid="panel-mouseenter-container ${id}"]`)), panels);
  check(present.length === panels.length, "layout docs/foxglove-layout.json: all panels shown", present.join(" "));

  // pixel counts per panel, on a screenshot decoded in the page
  const classes = { plotBlue: 0, plotOrange: 0, plotYellow: 0 };
  async function pixels() {
    const png = await page.screenshot({ encoding: "base64" });
    return page.evaluate(async (png, ids, classes) => {
      const img = new Image();
      img.src = `data:image/png;base64,${png}`;
      await img.decode();
      const c = document.createElement("canvas");
      c.width = img.width; c.height = img.height;
      const g = c.getContext("2d");
      g.drawImage(img, 0, 0);
      const out = {};
      for (const id of ids) {
        const el = document.querySelector(`[data-testid="panel-mouseenter-container ${id}"]`);
        if (!el) continue;
        const r = el.getBoundingClientRect();
        // skip the panel's toolbar and the floating legend (up to three entries: top 135 px)
        const skip = 135;
        const x0 = Math.round(r.left), y0 = Math.round(r.top + skip), w = Math.round(r.width), h = Math.round(r.height - skip);
        const d = g.getImageData(x0, y0, w, h).data;
        const n = { blue3d: 0, dark3d: 0, course3d: 0, plate3d: 0, roadAhead3d: 0 };
        for (const k of Object.keys(classes)) n[k] = 0;
        for (let i = 0; i < d.length; i += 4) {
          const R = d[i], G = d[i + 1], B = d[i + 2];
          // plot series by hue among the chromatic pixels (axes, grid and text are grey)
          const mx = Math.max(R, G, B), mn = Math.min(R, G, B);
          if (mx - mn > 50) {
            let hue;
            if (mx === R) hue = (60 * (G - B)) / (mx - mn);
            else if (mx === G) hue = 120 + (60 * (B - R)) / (mx - mn);
            else hue = 240 + (60 * (R - G)) / (mx - mn);
            if (hue < 0) hue += 360;
            if (hue >= 190 && hue <= 250) n.plotBlue++;
            else if (hue < 30 || hue > 340) n.plotOrange++;
            // the time cursor's line is a pale yellow (hue 40-50, chroma about 60): not a series
            else if (hue >= 40 && hue <= 65 && mx - mn > 90) n.plotYellow++;
          }
          if (B > 110 && B > R + 60 && B > G + 25) n.blue3d++;
          if (R < 50 && G < 50 && B < 50) n.dark3d++;
          if (R > 180 && G > 100 && G < 200 && B < 90) n.course3d++;
          // the EUSAMA plate (0.55, 0.55, 0.6), shaded: a grey with a little more blue
          if (R > 90 && R < 190 && Math.abs(R - G) < 8 && B - R >= 5 && B - R <= 25) n.plate3d++;
          // the road line (0.5 grey) in the right third of the panel: ahead of the wheel,
          // which the view follows at its centre
          const x = (i / 4) % w;
          if (x > (2 * w) / 3 && R > 100 && R < 160 && Math.abs(R - G) < 6 && Math.abs(G - B) < 6) n.roadAhead3d++;
        }
        out[id] = n;
      }
      return out;
    }, png, panels, classes);
  }
  // on the EUSAMA sweep the body acceleration's band (2 kHz, 25 to 2 Hz) covers its Wk RMS
  // line, and p_B covers p_C: only the series on top can be counted there
  const want = kind === "eusama" ? {
    "Plot!body": ["plotBlue"], "Plot!tyre": ["plotBlue"], "Plot!fv": ["plotBlue"],
    "Plot!pressures": ["plotBlue", "plotOrange"],
  } : {
    "Plot!body": ["plotBlue", "plotOrange"], "Plot!tyre": ["plotBlue"], "Plot!fv": ["plotBlue"],
    "Plot!pressures": ["plotBlue", "plotOrange", "plotYellow"],
  };
  // pixels of a series' hue in its panel below the legend; p_c_pa (yellow) lies mostly under
  // p_a_pa and p_b_pa, so it needs fewer (130 seen in the kerb strike, 60-160 in the road run);
  // the tyre force panel, which has no yellow series, is the control (it must show none)
  const MIN_PLOT = 300;
  const minFor = (k) => (k === "plotYellow" ? 30 : MIN_PLOT);
  const plotsDrawn = (px) => Object.entries(want).every(([id, ks]) => ks.every((k) => (px[id]?.[k] ?? 0) >= minFor(k)));
  const plotCounts = (px) => Object.entries(want).map(([id, ks]) => `${id} ${ks.map((k) => `${k} ${px[id]?.[k] ?? 0}`).join(" ")}`).join("; ");
  let px = (await poll("the plots to draw their series", pixels, plotsDrawn, { ms: 1.5 * TIMEOUT, show: plotCounts })).value;

  // 2. problems list
  await page.evaluate(() => [...document.querySelectorAll('[role="tab"]')].find((b) => b.innerText.trim() === "Problems")?.click());
  // the list is there once it says "No problems found" or lists an entry under its heading
  const problemsList = () => page.evaluate(() => {
    const t = document.body.innerText, i = t.indexOf("Problems");
    return i >= 0 ? t.slice(i, i + 400) : "";
  });
  const problems = (await poll('the Problems list to read "No problems found"', problemsList,
    (t) => t.includes("No problems found"), { show: (t) => t })).value;
  check(problems.includes("No problems found"), "Problems list has no entry",
    problems.includes("No problems found") ? "No problems found" : problems.slice(problems.indexOf("Problems"), problems.indexOf("Problems") + 400));
  await page.evaluate(() => [...document.querySelectorAll('[role="tab"]')].find((b) => b.innerText.trim() === "Topics")?.click());

  // 3. every panel has data
  for (const [id, ks] of Object.entries(want)) {
    const counts = ks.map((k) => `${k} ${px[id]?.[k] ?? 0} px`).join(", ");
    check(ks.every((k) => (px[id]?.[k] ?? 0) >= minFor(k)), `${id} draws its series`, counts);
  }
  const control = px["Plot!tyre"]?.plotYellow ?? 0;
  check(control < 10, "control: no yellow series pixels in Plot!tyre", `${control} px`);
  const logText = await page.evaluate(() => document.querySelector('[data-testid="panel-mouseenter-container RosOut!log"]')?.innerText ?? "");
  check(logText.includes("run starts"), "RosOut!log shows the run-start entry of /log");

  const course = kind === "course";
  // what lies under and ahead of the wheel: the course, the plate, or the road line
  const ground3d = (p) => (course ? p.course3d > 150 : kind === "eusama" ? p.plate3d > 500 : p.roadAhead3d > 60);
  const drawn3d = (px) => { const p = px["3D!car"] ?? {}; return p.blue3d > 2000 && p.dark3d > 2000 && ground3d(p); };
  const groundName = course ? "the course" : kind === "eusama" ? "the plate" : "the road ahead";
  // at open, before any seek: the car and what is under it. Foxglove 1.48 sometimes opens a
  // log with the 3D panel's frames only, no /scene at all (docs/viewing.md: seen on long logs
  // and, under CI's load, on the kerb strike): then nothing is drawn and the counts are
  // printed, not checked (the checks after the seek below cover the scene). When the car is
  // drawn, what is under it must be too (the layout's user scripts of a first try left the
  // road, the plate and the course undrawn at open: the `road` frame's transform was missing).
  let o3 = {};
  for (const start = Date.now(); Date.now() - start < 20000; await sleep(250)) {
    o3 = (await pixels())["3D!car"] ?? {};
    if (o3.blue3d > 2000 && o3.dark3d > 2000 && ground3d(o3)) break;
  }
  if (o3.blue3d > 2000) {
    check(o3.dark3d > 2000 && ground3d(o3), `3D!car draws the wheel and ${groundName} with the body at open, before any seek`, JSON.stringify(o3));
  } else {
    console.log(`note: the 3D panel opened without /scene (Foxglove 1.48's intermittent open; a seek draws it, checked below): ${JSON.stringify(o3)}`);
  }
  // the picture at open, then after playing for 2 s (the play button, then pause)
  await page.screenshot({ path: shot.replace(/\.png$/, "_open.png") });
  // The playback button's title: "Play" when paused, "Pause" while playing. Pressed by its
  // title, never toggled blindly: a press while the player was still loading (a slow first
  // open) used to be taken as the start of playback, the next press started it instead of
  // pausing, and the seeks below then raced the playing cursor to the end of the log.
  const button = async () => page.evaluate(() => {
    const b = [...document.querySelectorAll("button")].find((e) => /^(Play|Pause)$/.test(e.getAttribute("title") ?? e.getAttribute("aria-label") ?? ""));
    return b ? (b.getAttribute("title") ?? b.getAttribute("aria-label")) : null;
  });
  const press = async (title) => page.evaluate((title) => {
    const b = [...document.querySelectorAll("button")].find((e) => (e.getAttribute("title") ?? e.getAttribute("aria-label")) === title);
    b?.click();
    return !!b;
  }, title);
  await poll("the Play button", button, (b) => b === "Play", { show: (b) => `button ${b}` });
  const pressed = (await press("Play")) ? "Play" : null;
  await poll("playback to start (the Pause button)", button, (b) => b === "Pause", { show: (b) => `button ${b}` });
  await sleep(2000);
  // pause (a short log may have reached its end and paused by itself)
  if ((await button()) === "Pause") await press("Pause");
  await poll("playback to pause (the Play button)", button, (b) => b === "Play", { show: (b) => `button ${b}` });
  await sleep(1000);
  console.log(`     (played for 2 s with the ${pressed} button: the time field reads ${await page.$eval('[data-testid="PlaybackTime-text"] input', (i) => i.value)})`);
  await page.screenshot({ path: shot.replace(/\.png$/, "_play.png") });

  // 4. seek forward, then back to 0.2 s
  const slider = await page.$('[class*="Slider-root"]');
  const box = await slider.boundingBox();
  // the run's length from the data source's END TIME (the log starts at 0)
  const endTime = /END TIME\s+(\d+(?:\.\d+)?)/.exec(await text());
  const span = endTime ? Number(endTime[1]) : NaN;
  check(span > 0.5, "END TIME read from the data source", `${span} s`);
  const tFwd = Math.round(span * 0.75 * 10) / 10;
  const timeAt = () => page.$eval('[data-testid="PlaybackTime-text"] input', (i) => i.value);
  // the field shows a time of day ("12:01:04.000 AM GMT") or, once seconds are typed, seconds
  const secs = (v) => {
    if (/^\s*\d+(\.\d+)?\s*$/.test(v)) return Number(v);
    const m = /(\d+):(\d+):(\d+(?:\.\d+)?) /.exec(v);
    return m ? (Number(m[1]) % 12) * 3600 + Number(m[2]) * 60 + Number(m[3]) : NaN;
  };
  // click the slider at s seconds, then wait for the time field to read s
  const seek = async (s) => {
    await page.mouse.click(box.x + (box.width * s) / span, box.y + box.height / 2);
    return (await poll(`the time field to read ${s} s after the seek`, timeAt, (v) => Math.abs(secs(v) - s) < 0.05, { show: (v) => v })).value;
  };
  const tForward = await seek(tFwd);
  const tBack = await seek(0.2);
  check(Math.abs(secs(tForward) - tFwd) < 0.05 && Math.abs(secs(tBack) - 0.2) < 0.05, `seek to ${tFwd} s, then back to 0.2 s`, `${tForward} -> ${tBack}`);
  px = (await poll(`the 3D panel to draw the body, the wheel and ${groundName} after the seek back`, pixels, drawn3d,
    { show: (px) => JSON.stringify(px["3D!car"]) })).value;
  const p3 = px["3D!car"] ?? {};
  check(p3.blue3d > 2000, "3D!car draws the body box (/scene) after the seek back", `${p3.blue3d} px`);
  check(p3.dark3d > 2000, "3D!car draws the wheel (/scene) after the seek back", `${p3.dark3d} px`);
  if (course) {
    check(p3.course3d > 150, "3D!car draws the obstacle course (/scene/course) after the seek back", `${p3.course3d} px`);
  } else if (kind === "eusama") {
    check(p3.plate3d > 500, "3D!car draws the EUSAMA plate under the wheel (/scene) after the seek back", `${p3.plate3d} px`);
  } else {
    check(p3.roadAhead3d > 60, "3D!car draws the road ahead of the wheel (/scene) after the seek back", `${p3.roadAhead3d} px in the right third`);
  }
  if (kind !== "eusama") {
    check(p3.plate3d < 100 || course, "control: no plate drawn on a road", `${p3.plate3d} px`);
  }
  await page.screenshot({ path: shot });
  console.log(`screenshot: ${path.relative(repo, shot)}`);

  // /tf frames: the 3D panel's settings list the frames it knows
  await page.evaluate(() => {
    const el = document.querySelector('[data-testid="panel-mouseenter-container 3D!car"]');
    el?.querySelector('[data-testid="SettingsIcon"]')?.closest("button")?.click();
  });
  const transformsNode = () => page.evaluate(() =>
    [...document.querySelectorAll("*")].some((e) => e.childElementCount === 0 && /^Transforms/.test(e.textContent.trim())));
  await poll("the 3D panel's settings to show the Transforms node", transformsNode, (v) => v, { show: () => "no Transforms node" });
  await page.evaluate(() => {
    const all = [...document.querySelectorAll("*")].filter((e) => e.childElementCount === 0 && /^Transforms/.test(e.textContent.trim()));
    all[0]?.click();
  });
  const tfFrames = (tfText) => ["road", "wheel", "body"].filter((f) => new RegExp(`\\b${f}\\b`).test(tfText));
  const tfNow = async () => { const t = await text(); const i = t.indexOf("Transforms"); return i >= 0 ? t.slice(i, i + 400) : ""; };
  const tfText = (await poll("the Transforms node to list the frames road, wheel, body", tfNow, (t) => tfFrames(t).length === 3,
    { show: (t) => t.replace(/\s+/g, " ").slice(0, 200) })).value;
  const settings = await text();
  fs.writeFileSync(path.join(outDir, "foxglove_settings.txt"), settings);
  const frames = tfFrames(tfText);
  check(frames.length === 3, "3D!car settings list the /tf frames road, wheel, body after the seek back", tfText.replace(/\s+/g, " ").slice(0, 200));
  // 5. at the end of the run, the log panel shows the run's summary (its last /log entry)
  // typed into the time field as seconds (the field seeks to what is typed: a seek, which
  // backfills each panel, not a play; the arrow key's step plays and throws in the app when the
  // field lags the player, as it did with user scripts in the layout: "playUntil time must be
  // after the current time")
  await page.click('[data-testid="PlaybackTime-text"] input');
  await page.keyboard.down("Control"); await page.keyboard.press("a"); await page.keyboard.up("Control");
  await page.keyboard.type(span.toFixed(9));
  await page.keyboard.press("Enter");
  await page.evaluate(() => document.activeElement?.blur?.()); // out of the field
  const tEnd = (await poll(`the time field to read the end, ${span} s`, timeAt, (v) => secs(v) >= span - 5e-4, { show: (v) => v })).value;
  console.log(`     (time after typing the end time: ${tEnd})`);
  const logNow = () => page.evaluate(() => document.querySelector('[data-testid="panel-mouseenter-container RosOut!log"]')?.innerText ?? "");
  // a run's summary, or a recovered log's note that the run was killed
  const endWords = kind === "recovered" ? ["run killed: this log was recovered by qcar recover"]
    : kind === "eusama" ? ["run complete at t =", "EUSAMA ", " %", "φ_min"] : ["run complete at t =", " kN", " mm"];
  const endLog = (await poll(`RosOut!log to show "${endWords[0]}" at the end`, logNow, (t) => t.includes(endWords[0]),
    { show: (t) => t.slice(-300) })).value;
  check(endWords.every((w) => endLog.includes(w)), `RosOut!log shows the ${kind === "recovered" ? "kill note" : "run's summary"} (/log) at the end`,
    (endLog.split("\n").find((l) => l.includes(endWords[0].slice(0, 8))) ?? endLog.slice(-200)).slice(0, 200));
  // the end's picture once the plots have loaded the whole log (their pixel counts hold still;
  // FOXGLOVE_FIGURES=1, for `make viewer-figures`: up to 20 s more on the EUSAMA log)
  let before = "";
  if (process.env.FOXGLOVE_FIGURES === "1") await poll("the plots to hold still (the whole log loaded)", async () => {
    const now = plotCounts(await pixels());
    const still = now === before;
    before = now;
    await sleep(1500);
    return still;
  }, (v) => v, { ms: 60000, show: () => before });
  const endShot = shot.replace(/\.png$/, "_end.png");
  await page.screenshot({ path: endShot });
  console.log(`screenshot: ${path.relative(repo, endShot)}`);
  check(pageErrors.length === 0, "no uncaught page errors", pageErrors.join(" | ").slice(0, 300));
  status = failures.length === 0 ? 0 : 1;
} catch (e) {
  console.log(`FAIL ${e.stack ?? e}`);
} finally {
  await browser.close();
  server.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
console.log(`${status === 0 ? "foxglove check passed" : `foxglove check FAILED (${failures.join("; ")})`} in ${elapsed()}`);
process.exit(status);
