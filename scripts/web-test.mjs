// The web demo in a real browser: serves the page `bash scripts/web.sh` laid out (target/web,
// or $WEB_OUT) on 127.0.0.1, opens it in headless Chromium (Debian's `chromium`; SwiftShader
// gives it WebGL2 without a GPU), drives it over the DevTools protocol, and fails when
//   - "status: graph ready" and "status: 8 characters moving" are not logged within 60 s of
//     the page's load,
//   - the screenshot (taken once they are, to docs/web-demo.png or $WEB_SHOT) is blank,
//   - the console shows an error, an exception or a log line at ERROR level.
// Then it opens the page again with `?characters=100&bodies=0` (no mannequins: SwiftShader's
// frames would be too slow for the timing) and prints the motion systems' time per frame it
// logs ("timing: …").
//
//   node scripts/web-test.mjs     (Node 20 needs --experimental-websocket: rerun with it here)
//
// Only local addresses are used: the server listens on 127.0.0.1, Chromium's DevTools too.

import { spawn } from "node:child_process";
import { createServer } from "node:http";
import { mkdtempSync, readFileSync, writeFileSync, existsSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, extname, resolve, normalize } from "node:path";
import { inflateSync } from "node:zlib";

if (typeof WebSocket === "undefined") {
  // Node 20 has WebSocket behind a flag: run this script again with it.
  const child = spawn(process.execPath, ["--experimental-websocket", ...process.argv.slice(1)], {
    stdio: "inherit",
  });
  child.on("exit", (code) => process.exit(code ?? 1));
} else {
  main().then(
    (code) => process.exit(code),
    (e) => {
      console.error(`web-test: ${e.message}`);
      process.exit(1);
    },
  );
}

const LOAD_LIMIT_S = 60;
const TIMING_LIMIT_S = 240;

async function main() {
  const root = resolve(process.env.WEB_OUT ?? "target/web");
  const shot = resolve(process.env.WEB_SHOT ?? "docs/web-demo.png");
  if (!existsSync(join(root, "index.html"))) {
    throw new Error(`no page in ${root}: run bash scripts/web.sh first`);
  }
  const server = await serve(root);
  const url = `http://127.0.0.1:${server.address().port}/index.html`;
  const profile = mkdtempSync(join(tmpdir(), "web-test-"));
  const browser = spawn(
    process.env.CHROMIUM ?? "chromium",
    [
      "--headless=new",
      "--no-sandbox",
      "--use-angle=swiftshader",
      "--enable-unsafe-swiftshader",
      "--ignore-gpu-blocklist",
      "--window-size=1280,720",
      "--remote-debugging-address=127.0.0.1",
      "--remote-debugging-port=0",
      `--user-data-dir=${profile}`,
      "about:blank",
    ],
    { stdio: ["ignore", "ignore", "pipe"] },
  );
  let failures = [];
  try {
    const ws = await devtoolsAddress(browser);
    const cdp = await connect(ws);
    // 8 characters: the status lines, the screenshot, no error.
    const first = await openPage(cdp, url);
    const ready = await first.waitFor(/status: graph ready/, LOAD_LIMIT_S);
    const moving = await first.waitFor(/status: 8 characters moving/, LOAD_LIMIT_S);
    if (!ready || !moving) {
      failures.push(
        `${ready ? "" : "no 'graph ready' line; "}${moving ? "" : "no '8 characters moving' line; "}` +
          `within ${LOAD_LIMIT_S} s of load`,
      );
    } else {
      console.log(`web-test: ${ready.text} (${ready.at.toFixed(1)} s after load)`);
      console.log(`web-test: ${moving.text} (${moving.at.toFixed(1)} s after load)`);
    }
    await sleep(3000);
    const png = Buffer.from((await first.send("Page.captureScreenshot", { format: "png" })).data, "base64");
    writeFileSync(shot, png);
    const look = picture(png);
    console.log(
      `web-test: screenshot ${shot}: ${look.width}×${look.height}, ${look.colours} colours, ` +
        `${(look.unlike * 100).toFixed(1)} % of pixels unlike the commonest`,
    );
    if (look.colours < 64 || look.unlike < 0.05) failures.push("the screenshot is blank");
    failures.push(...first.errors);
    await first.close();
    // 100 characters: the motion systems' time per frame, as the page logs it.
    const second = await openPage(cdp, `${url}?characters=100&bodies=0`);
    const timing = await second.waitFor(/timing: /, TIMING_LIMIT_S);
    if (timing) console.log(`web-test: 100 characters: ${timing.text} (${timing.at.toFixed(1)} s after load)`);
    else failures.push(`no timing line for 100 characters within ${TIMING_LIMIT_S} s`);
    failures.push(...second.errors);
    await second.close();
  } finally {
    browser.kill("SIGKILL");
    server.close();
    await sleep(500);
    try {
      rmSync(profile, { recursive: true, force: true });
    } catch {
      // Chromium's last writes may still be landing; the folder is a temporary one.
    }
  }
  for (const f of failures) console.error(`web-test: FAILED: ${f}`);
  console.log(failures.length ? "web-test: failed" : "web-test: passed");
  return failures.length ? 1 : 0;
}

/** Serves `root` on 127.0.0.1 (a free port), with the types a browser needs for the module. */
function serve(root) {
  const types = { ".html": "text/html", ".js": "text/javascript", ".wasm": "application/wasm" };
  const server = createServer((req, res) => {
    const path = normalize(join(root, decodeURIComponent(new URL(req.url, "http://x").pathname)));
    if (!path.startsWith(root) || !existsSync(path)) {
      res.writeHead(404).end();
      return;
    }
    try {
      const body = readFileSync(path);
      res.writeHead(200, { "content-type": types[extname(path)] ?? "application/octet-stream" });
      res.end(body);
    } catch {
      res.writeHead(404).end();
    }
  });
  return new Promise((ok) => server.listen(0, "127.0.0.1", () => ok(server)));
}

/** The DevTools WebSocket address Chromium prints on start. */
function devtoolsAddress(browser) {
  return new Promise((ok, fail) => {
    let seen = "";
    const timer = setTimeout(() => fail(new Error(`chromium gave no DevTools address: ${seen}`)), 30000);
    browser.on("error", (e) => fail(new Error(`chromium did not start: ${e.message}`)));
    browser.stderr.on("data", (d) => {
      seen += d;
      const m = seen.match(/DevTools listening on (ws:\/\/\S+)/);
      if (m) {
        clearTimeout(timer);
        ok(m[1]);
      }
    });
  });
}

/** A DevTools connection: `send(method, params, session)` and event listeners. */
function connect(address) {
  const ws = new WebSocket(address);
  let next = 1;
  const waiting = new Map();
  const listeners = [];
  ws.onmessage = (m) => {
    const msg = JSON.parse(m.data);
    if (msg.id && waiting.has(msg.id)) {
      const { ok, fail } = waiting.get(msg.id);
      waiting.delete(msg.id);
      if (msg.error) fail(new Error(`${msg.error.message}`));
      else ok(msg.result);
    } else if (msg.method) {
      for (const l of listeners) l(msg);
    }
  };
  const cdp = {
    send(method, params = {}, sessionId) {
      const id = next++;
      ws.send(JSON.stringify({ id, method, params, sessionId }));
      return new Promise((ok, fail) => waiting.set(id, { ok, fail }));
    },
    on(listener) {
      listeners.push(listener);
    },
  };
  return new Promise((ok, fail) => {
    ws.onopen = () => ok(cdp);
    ws.onerror = () => fail(new Error(`no DevTools connection at ${address}`));
  });
}

/** Opens `url` in a new tab; collects its console lines and errors. */
async function openPage(cdp, url) {
  const { targetId } = await cdp.send("Target.createTarget", { url: "about:blank" });
  const { sessionId } = await cdp.send("Target.attachToTarget", { targetId, flatten: true });
  const lines = [];
  const errors = [];
  let loaded = performance.now();
  cdp.on((msg) => {
    if (msg.sessionId !== sessionId) return;
    const at = (performance.now() - loaded) / 1000;
    if (msg.method === "Runtime.consoleAPICalled") {
      // Bevy's log lines come as one styled string ("%cINFO%c file:line%c message") and the
      // styles: the string is the line.
      const [first, ...rest] = msg.params.args.map((a) => String(a.value ?? a.description ?? ""));
      const text = first.includes("%c") ? first.replace(/%c/g, "") : [first, ...rest].join(" ");
      lines.push({ text, at });
      if (process.env.WEB_TEST_VERBOSE) console.log(`  console.${msg.params.type}: ${text}`);
      if (msg.params.type === "error" || msg.params.type === "assert" || /^\s*ERROR\b/.test(text)) {
        errors.push(`console error: ${text}`);
      }
    } else if (msg.method === "Runtime.exceptionThrown") {
      const d = msg.params.exceptionDetails;
      errors.push(`exception: ${d.exception?.description ?? d.text}`);
    } else if (msg.method === "Log.entryAdded" && msg.params.entry.level === "error") {
      errors.push(`browser error: ${msg.params.entry.text} ${msg.params.entry.url ?? ""}`);
    }
  });
  const send = (method, params) => cdp.send(method, params, sessionId);
  await send("Runtime.enable");
  await send("Log.enable");
  await send("Page.enable");
  loaded = performance.now();
  await send("Page.navigate", { url });
  return {
    send,
    errors,
    async waitFor(pattern, limit) {
      for (;;) {
        const line = lines.find((l) => pattern.test(l.text));
        if (line) return { text: line.text.replace(/^.*?(status|timing): /, "$1: "), at: line.at };
        if ((performance.now() - loaded) / 1000 > limit) return null;
        await sleep(200);
      }
    },
    close: () => cdp.send("Target.closeTarget", { targetId }),
  };
}

const sleep = (ms) => new Promise((ok) => setTimeout(ok, ms));

/** How much a PNG shows: its size, distinct colours (5 bits a channel), and the share of
 * pixels unlike the commonest colour. Decodes 8-bit RGB and RGBA, as Chromium writes them. */
function picture(png) {
  let at = 8;
  let width = 0;
  let height = 0;
  let channels = 0;
  const data = [];
  while (at < png.length) {
    const len = png.readUInt32BE(at);
    const type = png.toString("ascii", at + 4, at + 8);
    const body = png.subarray(at + 8, at + 8 + len);
    if (type === "IHDR") {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      if (body[8] !== 8) throw new Error("the screenshot is not 8-bit");
      channels = { 2: 3, 6: 4 }[body[9]];
      if (!channels) throw new Error("the screenshot is neither RGB nor RGBA");
    } else if (type === "IDAT") {
      data.push(body);
    }
    at += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(data));
  const stride = width * channels;
  const pixels = Buffer.alloc(stride * height);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    for (let x = 0; x < stride; x++) {
      const v = raw[y * (stride + 1) + 1 + x];
      const a = x >= channels ? pixels[y * stride + x - channels] : 0;
      const b = y > 0 ? pixels[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? pixels[(y - 1) * stride + x - channels] : 0;
      const p = a + b - c;
      const pa = Math.abs(p - a);
      const pb = Math.abs(p - b);
      const pc = Math.abs(p - c);
      const paeth = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      const pred = [0, a, b, (a + b) >> 1, paeth][filter];
      pixels[y * stride + x] = (v + pred) & 255;
    }
  }
  const counts = new Map();
  for (let i = 0; i < pixels.length; i += channels) {
    const key = ((pixels[i] >> 3) << 10) | ((pixels[i + 1] >> 3) << 5) | (pixels[i + 2] >> 3);
    counts.set(key, (counts.get(key) ?? 0) + 1);
  }
  const commonest = Math.max(...counts.values());
  return { width, height, colours: counts.size, unlike: 1 - commonest / (width * height) };
}
