// shadediff reports: the inspector (pick two images, flicker / swipe / side by side, zoom and pan to
// single pixels, exposure, per-pixel values of every layer). Plain JavaScript, no network: image
// data arrives as <script src> files calling SD.put (file:// refuses fetch()); renders at exposure 0
// are their PNGs. Embedded at build time.
"use strict";
const SD = (() => {
  const raw = {}, decoded = {}, bitmaps = {};
  let meta = null;
  // Half-float bit pattern -> value, for all 65536 patterns.
  const half = new Float32Array(65536);
  for (let h = 0; h < 65536; ++h) {
    const s = h & 0x8000 ? -1 : 1, e = (h >> 10) & 31, m = h & 1023;
    half[h] = e === 0 ? s * m * 2 ** -24 : e === 31 ? (m ? NaN : s * Infinity) : s * (1 + m / 1024) * 2 ** (e - 15);
  }
  const MAGMA = [[0, 0, 4], [28, 16, 68], [79, 18, 123], [129, 37, 129], [181, 54, 122], [229, 80, 100],
                 [251, 135, 97], [254, 194, 135], [252, 253, 191]];
  function magma(t) {
    t = Math.min(Math.max(t, 0), 1) * 8;
    const i = Math.min(Math.floor(t), 7), f = t - i, a = MAGMA[i], b = MAGMA[i + 1];
    return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])];
  }
  function signed(t) {
    t = Math.min(Math.max(t, -1), 1);
    return t < 0 ? [50 * -t, 120 * -t, 255 * -t] : [255 * t, 150 * t, 30 * t];
  }
  const srgb = v => 255 * (v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055);

  function put(id, w, h, band, names, ints, bins) { raw[id] = {w, h, band, names, ints, bins}; }
  // Each data file loads once, though several images may share it (a bench job's renders).
  const scripts = {};
  function script(file) {
    return scripts[file] || (scripts[file] = new Promise((resolve, reject) => {
      const s = document.createElement("script");
      s.charset = "x-user-defined"; // byte b reads as code point b or 0xF700 + b: the low byte is b
      s.src = file;
      s.onload = resolve;
      s.onerror = () => reject(new Error(file + " did not load"));
      document.head.appendChild(s);
    }));
  }
  async function inflate(text) {
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }
  // One data file: {w, h, names, ints: {name: bool}, plane(name) -> Promise<Uint16Array>, at(name, x,
  // y) -> Promise<number>}; a band of a plane is inflated and undifferenced on first use, a whole
  // plane (every band) when it is drawn, one band when a pixel in it is hovered.
  function source(id) {
    if (!decoded[id]) decoded[id] = (async () => {
      if (!raw[id]) await script(meta.sources[id]);
      const d = raw[id], ints = {}, bands = {}, pending = {};
      d.names.forEach((name, p) => { ints[name] = !!d.ints[p]; });
      // A plane stored as an earlier plane's index has that plane's values.
      const real = name => { const p = d.names.indexOf(name); return typeof d.bins[p] === "number" ? d.names[d.bins[p]] : name; };
      const band = (name, b) => (name = real(name), bands[name + "#" + b] || (bands[name + "#" + b] = (async () => {
        const p = d.names.indexOf(name), rows = Math.min(d.band, d.h - b * d.band), n = rows * d.w;
        const bytes = await inflate(d.bins[p][b]), out = new Uint16Array(n);
        d.bins[p][b] = null;
        for (let y = 0; y < rows; ++y) {
          let prev = 0;
          for (let i = y * d.w, end = i + d.w; i < end; ++i) {
            prev = (prev + ((bytes[i] << 8) | bytes[n + i])) & 0xffff;
            out[i] = prev;
          }
        }
        return out;
      })()));
      const plane = name => pending[name] || (pending[name] = (async () => {
        if (!d.names.includes(name)) return null;
        const parts = await Promise.all(d.bins[d.names.indexOf(real(name))].map((_, b) => band(name, b)));
        const out = new Uint16Array(d.w * d.h);
        parts.forEach((part, b) => out.set(part, b * d.band * d.w));
        return out;
      })());
      // The value at (x, y) from its band alone (a half's value, or the integer).
      const at = async (name, x, y) => {
        const v = (await band(name, Math.floor(y / d.band)))[(y % d.band) * d.w + x];
        return ints[name] ? v : half[v];
      };
      return {id, w: d.w, h: d.h, names: d.names, ints, plane, at, cache: {}};
    })();
    return decoded[id];
  }
  const LAYERS = ["ambient", "diffuse", "specular", "emission"], RGB = ["R", "G", "B"];
  // A render's colour as three Float32Arrays: stored, or (where the report found it to hold at every
  // pixel) ambient + diffuse + specular + emission on objects and the one background colour elsewhere.
  function colour(src) {
    return src.cache.color || (src.cache.color = (async () => {
      const n = src.w * src.h, out = RGB.map(() => new Float32Array(n));
      if (src.names.includes("color.R")) {
        const p = await Promise.all(RGB.map(c => src.plane("color." + c)));
        for (let c = 0; c < 3; ++c) for (let i = 0; i < n; ++i) out[c][i] = half[p[c][i]];
        return out;
      }
      const bg = view(src.id).background, object = await src.plane("object");
      const layers = await Promise.all(LAYERS.map(l => Promise.all(RGB.map(c => src.plane(l + "." + c)))));
      for (let c = 0; c < 3; ++c) {
        const [a, d, s, e] = layers.map(l => l[c]), o = out[c];
        for (let i = 0; i < n; ++i) o[i] = object[i] === 0 ? bg[c] : half[a[i]] + half[d[i]] + half[s[i]] + half[e[i]];
      }
      return out;
    })());
  }
  const lum = (r, g, b, i) => 0.2126 * r[i] + 0.7152 * g[i] + 0.0722 * b[i];
  // A map's values (Float32Array): FLIP as stored; the signed luminance difference test - reference
  // (cmp::signedMap); the lost energy of a layer, max(reference - test luminance, 0) inside the mask
  // (cmp::analyzeLayer), from the two renders' data.
  function mapValues(v) {
    return mapCache[v.id] || (mapCache[v.id] = (async () => {
      const pair = await source(v.source), n = pair.w * pair.h, out = new Float32Array(n);
      if (v.plane === "flip") {
        const p = await pair.plane("flip");
        for (let i = 0; i < n; ++i) out[i] = half[p[i]];
        return out;
      }
      const [test, ref] = await Promise.all([source(v.test), source(v.against)]);
      if (v.plane === "signed") {
        const [t, r] = await Promise.all([colour(test), colour(ref)]);
        for (let i = 0; i < n; ++i) out[i] = lum(t[0], t[1], t[2], i) - lum(r[0], r[1], r[2], i);
        return out;
      }
      const layer = v.plane.replace("_lost", ""), mask = await pair.plane("mask");
      const planes = s => Promise.all(RGB.map(c => s.plane(layer + "." + c)));
      const [t, r] = await Promise.all([planes(test), planes(ref)]);
      for (let i = 0; i < n; ++i) {
        if (mask && !mask[i]) continue;
        const d = 0.2126 * half[r[0][i]] + 0.7152 * half[r[1][i]] + 0.0722 * half[r[2][i]]
                - (0.2126 * half[t[0][i]] + 0.7152 * half[t[1][i]] + 0.0722 * half[t[2][i]]);
        out[i] = d > 0 ? d : 0;
      }
      return out;
    })());
  }
  const mapCache = {};
  // sRGB bytes of linear values by their float's top 16 bits (sign, exponent, 7 mantissa bits; the
  // bucket's middle): within one 8-bit step of the exact encoding.
  const f32 = new Float32Array(1), u32 = new Uint32Array(f32.buffer);
  function srgbLut(k) {
    const lut = new Uint8ClampedArray(65536);
    for (let h = 0; h < 65536; ++h) {
      u32[0] = (h << 16 | 0x8000) >>> 0;
      const v = f32[0] * k;
      lut[h] = v > 0 ? srgb(v) : 0;
    }
    return lut;
  }

  // A view drawn into its own canvas at native size (renders through exposure, maps through their
  // colour map); a render at exposure 0 is its PNG, so the first picture needs no data at all.
  async function bitmap(view, exposure) {
    const key = view.id + (view.kind === "render" ? "@" + exposure : "");
    if (bitmaps[key]) return bitmaps[key];
    if (view.kind === "render" && exposure === 0 && view.png) {
      const img = new Image();
      img.src = view.png;
      await img.decode();
      return (bitmaps[key] = img);
    }
    const w = meta.width, h = meta.height, n = w * h;
    const c = document.createElement("canvas");
    c.width = w; c.height = h;
    const ctx = c.getContext("2d"), img = ctx.createImageData(w, h), px = img.data;
    if (view.kind === "render") {
      const lut = srgbLut(2 ** exposure), [r, g, b] = await colour(await source(view.source));
      const bits = a => new Uint32Array(a.buffer);
      const [rb, gb, bb] = [bits(r), bits(g), bits(b)];
      for (let i = 0; i < n; ++i) {
        px[4 * i] = lut[rb[i] >>> 16]; px[4 * i + 1] = lut[gb[i] >>> 16]; px[4 * i + 2] = lut[bb[i] >>> 16]; px[4 * i + 3] = 255;
      }
    } else {
      const steps = 1024, lut = new Uint8ClampedArray(3 * (steps + 1)), signedMap = view.colormap === "signed";
      for (let j = 0; j <= steps; ++j) {
        const rgb = signedMap ? signed(2 * j / steps - 1) : magma(j / steps);
        lut[3 * j] = rgb[0]; lut[3 * j + 1] = rgb[1]; lut[3 * j + 2] = rgb[2];
      }
      const vals = await mapValues(view), lo = signedMap ? -1 : 0, span = signedMap ? 2 : 1;
      for (let i = 0; i < n; ++i) {
        const t = Number.isFinite(vals[i]) ? vals[i] / view.scale : 0;
        const j = 3 * Math.round((Math.min(Math.max(t, lo), 1) - lo) / span * steps);
        px[4 * i] = lut[j]; px[4 * i + 1] = lut[j + 1]; px[4 * i + 2] = lut[j + 2]; px[4 * i + 3] = 255;
      }
    }
    ctx.putImageData(img, 0, 0);
    bitmaps[key] = c;
    return c;
  }

  // The inspector: state, drawing, events.
  const st = {a: null, b: null, mode: "flicker", shown: "a", swipe: 0.5, exposure: 0, s: 1, ox: 0, oy: 0,
              timer: null, hover: null};
  let el = {};
  const view = id => meta.views.find(v => v.id === id);
  const fmt = v => Number.isFinite(v) ? (Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-4) ? v.toExponential(4) : v.toFixed(5)) : String(v);

  function fit() {
    const c = el.cvA;
    st.s = c.width / meta.width;
    st.ox = 0; st.oy = (c.height - meta.height * st.s) / 2;
  }
  function layout() {
    const side = st.mode === "side", total = el.stage.clientWidth || 800;
    const fitHeight = Math.floor((window.innerHeight || 800) * 0.7 * meta.width / meta.height);
    const w = Math.min(Math.floor(side ? (total - 4) / 2 : total), fitHeight);
    const h = Math.round(w * meta.height / meta.width);
    for (const c of [el.cvA, el.cvB]) if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    el.cvB.classList.toggle("hidden", !side);
  }
  function paint(ctx, bmp) {
    ctx.setTransform(st.s, 0, 0, st.s, st.ox, st.oy);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(bmp, 0, 0);
  }
  async function draw() {
    const [ba, bb] = await Promise.all([bitmap(st.a, st.exposure), bitmap(st.b, st.exposure)]);
    const ca = el.cvA.getContext("2d"), cb = el.cvB.getContext("2d");
    for (const ctx of [ca, cb]) { ctx.setTransform(1, 0, 0, 1, 0, 0); ctx.fillStyle = "#000"; ctx.fillRect(0, 0, el.cvA.width, el.cvA.height); }
    if (st.mode === "side") { paint(ca, ba); paint(cb, bb); }
    else if (st.mode === "flicker") paint(ca, st.shown === "a" ? ba : bb);
    else {
      paint(ca, ba);
      const x = Math.round(st.swipe * el.cvA.width);
      ca.save(); ca.setTransform(1, 0, 0, 1, 0, 0);
      ca.beginPath(); ca.rect(x, 0, el.cvA.width - x, el.cvA.height); ca.clip();
      paint(ca, bb); ca.restore();
      ca.setTransform(1, 0, 0, 1, 0, 0); ca.fillStyle = "#fff"; ca.fillRect(x, 0, 1, el.cvA.height);
    }
    el.shownLabel.textContent = st.mode === "flicker" ? "showing " + (st.shown === "a" ? st.a.label : st.b.label)
      : st.mode === "swipe" ? "left: " + st.a.label + ", right: " + st.b.label : "left: " + st.a.label + ", right: " + st.b.label;
    el.zoomLabel.textContent = st.s.toFixed(st.s < 10 ? 2 : 0) + " screen px per image pixel";
    if (st.hover) readout(st.hover[0], st.hover[1]);
  }
  function zoomAt(factor, cx, cy) {
    const s = Math.min(Math.max(st.s * factor, 0.05), 256);
    st.ox = cx - (cx - st.ox) * s / st.s; st.oy = cy - (cy - st.oy) * s / st.s; st.s = s;
    draw();
  }
  function pixelAt(ev) {
    const r = ev.target.getBoundingClientRect();
    const cx = (ev.clientX - r.left) * ev.target.width / r.width, cy = (ev.clientY - r.top) * ev.target.height / r.height;
    return [cx, cy, Math.floor((cx - st.ox) / st.s), Math.floor((cy - st.oy) / st.s)];
  }
  // What the readout shows at (x, y): a render's every layer (only the bands there are inflated;
  // a colour left out of the data is summed as colour() does), or a map's value.
  async function values(v, x, y) {
    const out = {};
    if (v.kind === "render") {
      const src = await source(v.source), has = name => src.names.includes(name);
      const rgb = layer => Promise.all(RGB.map(c => src.at(layer + "." + c, x, y)));
      const layers = {};
      for (const layer of LAYERS) if (has(layer + ".R")) layers[layer] = await rgb(layer);
      if (has("color.R")) out.color = await rgb("color");
      else {
        const bg = view(src.id).background, object = await src.at("object", x, y);
        out.color = RGB.map((_, c) => object === 0 ? bg[c] : Math.fround(LAYERS.reduce((sum, l) => sum + layers[l][c], 0)));
      }
      Object.assign(out, layers);
      if (has("depth")) out.depth = [await src.at("depth", x, y)];
      if (has("object")) out.object = [await src.at("object", x, y)];
    } else {
      out[v.plane] = [(await mapValues(v))[y * meta.width + x]];
    }
    return out;
  }
  async function readout(x, y) {
    if (x < 0 || y < 0 || x >= meta.width || y >= meta.height) { el.coord.textContent = "outside the image"; return; }
    st.hover = [x, y];
    const [va, vb] = await Promise.all([values(st.a, x, y), values(st.b, x, y)]);
    el.coord.textContent = "pixel x " + x + ", y " + y;
    const keys = [...new Set([...Object.keys(va), ...Object.keys(vb)])];
    // Names and labels come from the scene (OBJ file names): text, never markup.
    const esc = t => String(t).replace(/[&<>"']/g, c => "&#" + c.charCodeAt(0) + ";");
    // A view's own object names (the bench's jobs differ), else the page's.
    const name = (v, id) => id === 0 ? "background" : esc((v.objects || meta.objects)[id - 1] || "object " + id) + " (id " + id + ")";
    const cell = (vals, k, v) => !vals ? "" : k === "object" ? name(v, vals[0]) : vals.map(fmt).join(" ");
    let html = "<tr><th>x " + x + ", y " + y + "</th><th>A: " + esc(st.a.label) + "</th><th>B: " + esc(st.b.label) + "</th><th>B - A</th></tr>";
    for (const k of keys) {
      const a = va[k], b = vb[k];
      const d = a && b && k !== "object" && a.length === b.length ? b.map((v, j) => v - a[j]) : null;
      html += "<tr><td>" + esc(k) + "</td><td id='ro-a-" + k + "'>" + cell(a, k, st.a) + "</td><td id='ro-b-" + k + "'>" + cell(b, k, st.b) +
              "</td><td id='ro-d-" + k + "'>" + (d ? d.map(fmt).join(" ") : k === "object" && a && b ? (a[0] === b[0] ? "same" : "differs") : "") + "</td></tr>";
    }
    el.readout.innerHTML = html;
  }
  function setMode(mode) {
    st.mode = mode;
    for (const b of el.modes) b.classList.toggle("on", b.dataset.mode === mode);
    el.swipeLabel.classList.toggle("hidden", mode !== "swipe");
    layout(); fit(); draw();
  }
  function setTimer(on) {
    clearInterval(st.timer); st.timer = null;
    if (on) st.timer = setInterval(() => { st.shown = st.shown === "a" ? "b" : "a"; if (st.mode === "flicker") draw(); }, 500);
  }
  function choose(a, b) {
    if (a) { st.a = view(a); el.selA.value = a; }
    if (b) { st.b = view(b); el.selB.value = b; }
    return draw();
  }
  async function init(m) {
    meta = m;
    const $ = id => document.getElementById(id);
    el = {stage: $("sd-stage"), cvA: $("sd-cv-a"), cvB: $("sd-cv-b"), selA: $("sd-a"), selB: $("sd-b"), swipe: $("sd-swipe"),
          swipeLabel: $("sd-swipe-label"), exposure: $("sd-exposure"), expLabel: $("sd-exposure-label"), readout: $("sd-readout"), coord: $("sd-coord"),
          shownLabel: $("sd-shown"), zoomLabel: $("sd-zoom"), modes: [...document.querySelectorAll("#sd-inspector [data-mode]")]};
    for (const sel of [el.selA, el.selB])
      for (const v of meta.views) sel.add(new Option(v.label, v.id));
    el.selA.onchange = () => choose(el.selA.value, null);
    el.selB.onchange = () => choose(null, el.selB.value);
    for (const b of el.modes) b.onclick = () => setMode(b.dataset.mode);
    el.swipe.oninput = () => { st.swipe = el.swipe.value / 1000; draw(); };
    el.exposure.oninput = () => { st.exposure = Number(el.exposure.value); el.expLabel.textContent = (st.exposure >= 0 ? "+" : "") + st.exposure + " EV"; draw(); };
    $("sd-flip").onclick = () => { st.shown = st.shown === "a" ? "b" : "a"; draw(); };
    $("sd-timed").onchange = ev => setTimer(ev.target.checked);
    $("sd-zoom-in").onclick = () => zoomAt(2, el.cvA.width / 2, el.cvA.height / 2);
    $("sd-zoom-out").onclick = () => zoomAt(0.5, el.cvA.width / 2, el.cvA.height / 2);
    $("sd-fit").onclick = () => { fit(); draw(); };
    $("sd-one").onclick = () => zoomAt(1 / st.s, el.cvA.width / 2, el.cvA.height / 2);
    document.addEventListener("keydown", ev => {
      if (ev.target.tagName === "INPUT" || ev.target.tagName === "SELECT") return;
      if (ev.key === "f" || ev.key === " ") { if (st.mode === "flicker") { st.shown = st.shown === "a" ? "b" : "a"; draw(); ev.preventDefault(); } }
    });
    let drag = null;
    for (const c of [el.cvA, el.cvB]) {
      c.addEventListener("wheel", ev => { ev.preventDefault(); const [cx, cy] = pixelAt(ev); zoomAt(ev.deltaY < 0 ? 1.25 : 0.8, cx, cy); }, {passive: false});
      c.addEventListener("mousedown", ev => { drag = [ev.clientX, ev.clientY, st.ox, st.oy]; });
      c.addEventListener("mousemove", ev => {
        if (drag && ev.buttons) { st.ox = drag[2] + ev.clientX - drag[0]; st.oy = drag[3] + ev.clientY - drag[1]; draw(); return; }
        const [, , x, y] = pixelAt(ev); readout(x, y);
      });
    }
    document.addEventListener("mouseup", () => { drag = null; });
    for (const f of document.querySelectorAll("[data-inspect]"))
      f.addEventListener("click", () => { choose(f.dataset.inspectA || null, f.dataset.inspect); document.getElementById("inspector").scrollIntoView(); });
    window.addEventListener("resize", () => { layout(); fit(); draw(); });
    st.a = meta.views[0]; st.b = view(meta.initial || meta.views[Math.min(1, meta.views.length - 1)].id);
    el.selA.value = st.a.id; el.selB.value = st.b.id;
    layout(); fit(); setMode("flicker");
    await draw();
    document.body.dataset.inspector = "ready";
    document.body.dataset.readyMs = performance.now().toFixed(0); // since navigation start (bench/report_load.py)
    // Then, while the reader looks, the bands under the image's centre for the first hover.
    const cx = meta.width >> 1, cy = meta.height >> 1;
    setTimeout(() => Promise.all([values(st.a, cx, cy), values(st.b, cx, cy)])
      .then(() => { document.body.dataset.hoverMs = performance.now().toFixed(0); }, () => {}), 0);
  }
  // What tests and benchmarks read: the view transform, and the page's state.
  return {put, init, state: st, choose, half, source};
})();
