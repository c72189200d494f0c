// fvr view: the browser side. The view state (direction d, up u, centre c, pixel spacing ps)
// lives here; the server renders what it is asked for over the WebSocket at /ws and answers
// each render with a JSON header and the W*H grey bytes (row 0 at the top). The page's URL
// carries the server's secret token (?token=...), which the WebSocket presents in turn.
// Geometry as in CONVENTIONS.md: right = d x up; pixel (a, b) is centred at
// c + (a - (W-1)/2) ps right - (b - (H-1)/2) ps up.
'use strict';

(function () {
  // --- Vector maths ----------------------------------------------------------------------

  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
    a[0] * b[1] - a[1] * b[0]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const norm = (a) => Math.sqrt(dot(a, a));
  // +0 instead of -0, so that no sign of zero differs between the page and the command line
  const clean = (a) => a.map((x) => x + 0);
  const normalize = (a) => {
    const n = norm(a);
    return n > 0 ? clean(scale(a, 1 / n)) : [0, 0, 0];
  };

  // An orthonormal (d, u): u made orthogonal to d, as the renderer does.
  function orthonormalize(d, u) {
    const dn = normalize(d);
    let un = sub(u, scale(dn, dot(u, dn)));
    if (norm(un) < 1e-9) {  // u parallel to d: any perpendicular will do
      const k = Math.abs(dn[2]) < 0.9 ? [0, 0, 1] : [0, 1, 0];
      un = sub(k, scale(dn, dot(k, dn)));
    }
    return { d: dn, u: normalize(un) };
  }

  // Maps world vectors from the frame (d, u, right) onto the frame (d2, u2, right2).
  function frameMap(d, u, d2, u2) {
    const r = cross(d, u), r2 = cross(d2, u2);
    return (v) => add(add(scale(r2, dot(v, r)), scale(u2, dot(v, u))), scale(d2, dot(v, d)));
  }

  const DEG = Math.PI / 180;
  const DEGREES_PER_PIXEL = 0.5;

  // Trackball: a drag of (dx, dy) screen pixels (dy down) turns the volume with the pointer
  // about the rotation centre: horizontally about u, vertically about right. Dragging right,
  // the front of the volume (towards -d) moves right: d' = d cos t + right sin t. Dragging
  // down, it moves down: d' = d cos t - u sin t, u' = u cos t + d sin t.
  function rotateView(view, dx, dy, pivot) {
    let { d, u } = view;
    const th = dx * DEGREES_PER_PIXEL * DEG, ph = dy * DEGREES_PER_PIXEL * DEG;
    if (th !== 0) {
      const r = cross(d, u);
      d = add(scale(d, Math.cos(th)), scale(r, Math.sin(th)));
    }
    if (ph !== 0) {
      const d1 = sub(scale(d, Math.cos(ph)), scale(u, Math.sin(ph)));
      u = add(scale(u, Math.cos(ph)), scale(d, Math.sin(ph)));
      d = d1;
    }
    const o = orthonormalize(d, u);
    // The image centre turns with the camera about the pivot, so a pan offset stays on screen
    const map = frameMap(view.d, view.u, o.d, o.u);
    const c = clean(add(pivot, map(sub(view.c, pivot))));
    return { d: o.d, u: o.u, c, ps: view.ps };
  }

  // Pan: the content follows the pointer (dx, dy in image pixels, dy down).
  function panView(view, dx, dy) {
    const r = cross(view.d, view.u);
    const c = add(add(view.c, scale(r, -dx * view.ps)), scale(view.u, dy * view.ps));
    return { d: view.d, u: view.u, c: clean(c), ps: view.ps };
  }

  // Keys 1-6: views along +x, -x, +y, -y, +z, -z; up +z except for the z views (up +y).
  function axisView(k) {
    const axis = Math.floor(k / 2), sign = k % 2 === 0 ? 1 : -1;
    const d = [0, 0, 0];
    d[axis] = sign;
    return { d: clean(d), u: axis === 2 ? [0, 1, 0] : [0, 0, 1] };
  }

  // LPS letters: +x left, +y posterior, +z superior.
  const LPS = [['L', 'R'], ['P', 'A'], ['S', 'I']];
  function axisLetter(v) {
    let best = 0;
    for (let k = 1; k < 3; ++k) if (Math.abs(v[k]) > Math.abs(v[best])) best = k;
    return LPS[best][v[best] >= 0 ? 0 : 1];
  }
  function edgeLabels(d, u) {
    const r = cross(d, u);
    return { right: axisLetter(r), left: axisLetter(scale(r, -1)), top: axisLetter(u),
      bottom: axisLetter(scale(u, -1)) };
  }

  // A number for people to read: `digits` significant digits (4 by default), trailing zeros
  // dropped, an exponent below 0.001 and from 10^6 (-7.841, 0.3535, 12.5, 2.891e-6).
  function forPeople(x, digits) {
    if (!Number.isFinite(x)) return String(x);
    const r = Number(x.toPrecision(digits || 4)) + 0, a = Math.abs(r);
    if (a !== 0 && (a < 1e-3 || a >= 1e6))
      return r.toExponential().replace('e+', 'e');
    return String(r);
  }

  // A number for the command line: the shortest decimal that reads back as the same double
  // (ECMAScript's Number to String), so -7.841 and not -7.8410000000000002; exact all the same.
  function formatNumber(x) {
    if (!Number.isFinite(x)) throw new Error('not a finite number: ' + x);
    return String(x + 0);  // +0: no sign of zero
  }
  const formatVec = (v) => v.map(formatNumber).join(',');

  const shellWord = (s) => (/^[A-Za-z0-9_.,:+=\/-]+$/.test(s) ? s : "'" + s.replace(/'/g, "'\\''") + "'");

  function filterSpec(kind, cutoff, gain) {
    if (!kind) return '';
    if (!(cutoff > 0)) throw new Error('the filter cut-off must be a positive number');
    if (kind === 'highboost') {
      if (!(gain >= 0)) throw new Error('the high-boost gain must be a number >= 0');
      return 'highboost:' + String(gain) + ',' + String(cutoff);
    }
    return kind + ':' + String(cutoff);
  }

  // --shade's value: the light direction typed as x,y,z and the ambient share.
  function shadeSpec(text, ambient) {
    const v = String(text).split(',').map((t) => Number(t.trim()));
    if (v.length !== 3 || !v.every(Number.isFinite))
      throw new Error('the light direction must be three numbers x,y,z');
    if (v.every((x) => x === 0)) throw new Error('the light direction must not be zero');
    if (!(ambient >= 0 && ambient <= 1)) throw new Error('the ambient share must be in [0, 1]');
    return formatVec(v) + ',' + formatNumber(ambient);
  }

  // The fvr render command that writes the same PNG as the view.
  function renderCommand(source, v) {
    const parts = ['fvr', 'render'];
    if (source) parts.push(source);
    parts.push('--view-dir', formatVec(v.direction), '--up', formatVec(v.up),
      '--center', formatVec(v.center), '--size', v.width + 'x' + v.height,
      '--pixel-spacing', formatNumber(v.pixel_spacing));
    if (Array.isArray(v.window))
      parts.push('--window', formatNumber(v.window[0]) + ',' + formatNumber(v.window[1]));
    if (v.invert) parts.push('--invert');
    if (v.filter) parts.push('--filter', shellWord(v.filter));
    if (v.depth_cue > 0) parts.push('--depth-cue', formatNumber(v.depth_cue));
    if (v.shade) parts.push('--shade', v.shade);
    if (v.tolerance > 0) parts.push('--tolerance', String(v.tolerance));
    parts.push('-o', 'view.png');
    return parts.join(' ');
  }

  // The image size for a resolution choice: the longer side gets N pixels, the aspect of the
  // default size is kept.
  function sizeFor(choice, defW, defH, maxSize) {
    if (choice === 'default' || !(Number(choice) > 0)) return { w: defW, h: defH };
    const n = Math.min(Number(choice), maxSize || Infinity);
    if (defW >= defH) return { w: n, h: Math.max(1, Math.min(n, Math.round((n * defH) / defW))) };
    return { w: Math.max(1, Math.min(n, Math.round((n * defW) / defH))), h: n };
  }

  // The size for the choice 'fit': the default's aspect, as large as fits (w, h) device pixels.
  function fitSize(w, h, defW, defH, maxSize) {
    const s = Math.min(w / defW, h / defH);
    const n = Math.round(Math.max(defW, defH) * (Number.isFinite(s) && s > 0 ? s : 1));
    return sizeFor(String(Math.max(16, n)), defW, defH, maxSize);
  }

  // The displayed size of a w x h frame in a box of (boxW, boxH): as large as fits, its aspect
  // kept.
  function displaySize(w, h, boxW, boxH) {
    const s = Math.max(0, Math.min(boxW / w, boxH / h));
    return { w: w * s, h: h * s };
  }

  const pure = { dot, cross, normalize, orthonormalize, rotateView, panView, axisView,
    edgeLabels, forPeople, formatNumber, renderCommand, filterSpec, shadeSpec, sizeFor, fitSize,
    displaySize };
  if (typeof document === 'undefined') {  // loaded outside a page (unit checks): maths only
    globalThis.fvrViewerMath = pure;
    return;
  }

  // --- Page ------------------------------------------------------------------------------

  const $ = (id) => document.getElementById(id);
  const canvas = $('canvas'), triad = $('triad'), stageArea = $('stage-area');
  const ctx = canvas.getContext('2d');
  const el = {
    lo: $('lo'), hi: $('hi'), loValue: $('lo-value'), hiValue: $('hi-value'),
    preset: $('preset'), invert: $('invert'), resolution: $('resolution'),
    colormap: $('colormap'),
    accuracy: $('accuracy'), filter: $('filter'), cutoff: $('cutoff'), gain: $('gain'),
    depthcue: $('depthcue'), cue: $('cue'), shading: $('shading'), light: $('light'),
    ambient: $('ambient'),
    save: $('save'), copy: $('copy'), command: $('command'), ms: $('ms'), fps: $('fps'),
    status: $('status'), source: $('source'), sizeReadout: $('size-readout'),
    viewReadout: $('view-readout'),
    labels: { top: $('label-top'), bottom: $('label-bottom'), left: $('label-left'),
      right: $('label-right') },
  };

  const IDLE_MS = 150;       // no movement for this long: the drag has paused, render in full
  const PREVIEW_LEVEL = 2;   // progressive-refinement level while interacting
  const REPLY_TIMEOUT_MS = 20000;

  let info = null;
  let ws = null;
  let view = null;                    // {d, u, c, ps}
  let size = { w: 256, h: 256 };
  let windowSetting = 'auto';         // 'auto' or [lo, hi]
  let sliderRangeSet = false;
  let version = 0;                    // bumped on every change of what the image depends on
  let nextId = 1;
  const sent = new Map();             // id -> {level, version, type}
  let inFlight = null;                // id of the one outstanding render
  let inFlightTimer = null;
  let lastSentVersion = -1, lastFullSentVersion = -1;
  let fullErrorVersion = -1;
  let active = false;                 // a drag or wheel is in progress (moved within IDLE_MS)
  let idleTimer = null;
  let drag = null;                    // {mode, x, y, pointerId, startWindow}
  let displayedId = 0;
  let displayed = null;               // Uint8Array of the displayed frame
  let imageData = null;
  let lastFrame = null;               // {id, width, height, level, window}
  let lastFull = null;                // {id, width, height, window, version, request}
  let rafPending = false;
  let pendingHeader = null;           // a frame or png header waiting for its binary message
  const saves = new Map();            // id -> true
  const frameTimes = [];
  const settleWaiters = [];

  let resolveReady, rejectReady;
  const ready = new Promise((res, rej) => { resolveReady = res; rejectReady = rej; });
  let isReady = false;

  function setStatus(text, isError) {
    el.status.textContent = text;
    el.status.classList.toggle('error', !!isError);
  }

  // --- View state ------------------------------------------------------------------------

  function defaultView() {
    const base = sizeFor('default', info.default_width, info.default_height, info.max_size);
    const longer = Math.max(size.w, size.h), baseLonger = Math.max(base.w, base.h);
    return { d: [0, 1, 0], u: [0, 0, 1], c: clean(info.center.slice()),
      ps: (info.pixel_spacing * baseLonger) / longer };
  }

  function changed() {
    ++version;
    updateOrientation();
    schedule();
    checkSettled();
  }

  function setView(v) {
    view = v;
    changed();
  }

  // The window that a full render of the current state uses, as concrete numbers when known.
  function concreteWindow() {
    if (Array.isArray(windowSetting)) return windowSetting.slice();
    return lastFull ? lastFull.window.slice() : 'auto';
  }

  function tolerance() { return Number(el.accuracy.value) || 0; }

  function currentFilter() {
    return filterSpec(el.filter.value, Number(el.cutoff.value), Number(el.gain.value));
  }

  function depthCue() { return el.depthcue.checked ? Number(el.cue.value) : 0; }

  function currentShade() {
    return el.shading.checked ? shadeSpec(el.light.value, Number(el.ambient.value)) : '';
  }

  function safeShade() {
    try { return currentShade(); } catch (e) { return ''; }
  }

  function viewFields(windowValue) {
    return {
      direction: view.d.slice(), up: view.u.slice(), center: view.c.slice(),
      width: size.w, height: size.h, pixel_spacing: view.ps, window: windowValue,
      invert: el.invert.checked, filter: currentFilter(), tolerance: tolerance(),
      depth_cue: depthCue(), shade: currentShade(),
    };
  }

  function state() {
    return {
      direction: view ? view.d.slice() : null, up: view ? view.u.slice() : null,
      center: view ? view.c.slice() : null, pixel_spacing: view ? view.ps : null,
      width: size.w, height: size.h,
      window: Array.isArray(windowSetting) ? windowSetting.slice() : 'auto',
      invert: el.invert.checked, filter: safeFilter(), tolerance: tolerance(), version,
      depth_cue: depthCue(), shade: safeShade(),
    };
  }

  function safeFilter() {
    try { return currentFilter(); } catch (e) { return ''; }
  }

  function command() {
    if (!info || !view) return '';
    const v = viewFields(concreteWindow());
    return renderCommand(info.source || '', {
      direction: v.direction, up: v.up, center: v.center, width: v.width, height: v.height,
      pixel_spacing: v.pixel_spacing, window: v.window, invert: v.invert, filter: v.filter,
      tolerance: v.tolerance, depth_cue: v.depth_cue, shade: v.shade,
    });
  }

  // --- Requests (progressive refinement, one outstanding render) --------------------------

  function schedule() {
    if (rafPending) return;
    rafPending = true;
    let done = false;
    const run = () => {
      if (done) return;
      done = true;
      rafPending = false;
      pump();
    };
    requestAnimationFrame(run);
    setTimeout(run, 100);  // a hidden tab gets no animation frames
  }

  function pump() {
    if (!ws || ws.readyState !== WebSocket.OPEN || !info || !view) return;
    if (inFlight !== null) return;  // sent again when the answer arrives
    if (saves.size > 0) return;     // a render sent behind a save could be dropped
    if (active) {
      if (version !== lastSentVersion) sendRender(PREVIEW_LEVEL);
    } else if (version !== lastFullSentVersion) {
      sendRender(0);
    }
  }

  function sendRender(level) {
    let fields;
    try {
      fields = viewFields(windowSetting);
    } catch (e) {
      setStatus(e.message, true);
      lastSentVersion = version;
      if (level === 0) { lastFullSentVersion = version; fullErrorVersion = version; }
      checkSettled();
      return;
    }
    const id = nextId++;
    const msg = Object.assign({ type: 'render', id, level }, fields);
    sent.set(id, { type: 'render', level, version, window: fields.window });
    lastSentVersion = version;
    if (level === 0) lastFullSentVersion = version;
    inFlight = id;
    clearTimeout(inFlightTimer);
    inFlightTimer = setTimeout(() => {
      if (inFlight === id) {
        setStatus('no answer from the server for frame ' + id, true);
        dropped(id);
        schedule();
      }
    }, REPLY_TIMEOUT_MS);
    ws.send(JSON.stringify(msg));
  }

  // A request that will get no frame (superseded on the server, or timed out): send again.
  function dropped(id) {
    const req = sent.get(id);
    sent.delete(id);
    if (inFlight === id) { inFlight = null; clearTimeout(inFlightTimer); }
    if (req && req.type === 'render') {
      if (lastSentVersion === req.version) lastSentVersion = -1;
      if (req.level === 0 && lastFullSentVersion === req.version) lastFullSentVersion = -1;
    }
  }

  // Every answer with id n means the server is done with the renders sent before n.
  function answered(id) {
    for (const [k, req] of Array.from(sent)) if (k < id && req.type === 'render') dropped(k);
    sent.delete(id);
    if (inFlight !== null && inFlight <= id) { inFlight = null; clearTimeout(inFlightTimer); }
  }

  function startActive() {
    active = true;
    clearTimeout(idleTimer);
    idleTimer = setTimeout(stopActive, IDLE_MS);
  }

  function stopActive() {
    clearTimeout(idleTimer);
    idleTimer = null;
    if (!active) return;
    active = false;
    schedule();
    checkSettled();
  }

  function isSettled() {
    return !active && !drag && inFlight === null && lastFull !== null &&
      lastFull.version === version && displayedId === lastFull.id;
  }

  function checkSettled() {
    if (settleWaiters.length === 0) return;
    if (isSettled()) {
      for (const w of settleWaiters.splice(0)) w.resolve(lastFrame);
    } else if (fullErrorVersion === version && inFlight === null && !active && !drag) {
      for (const w of settleWaiters.splice(0)) w.reject(new Error(el.status.textContent));
    }
  }

  function settled() {
    return new Promise((resolve, reject) => {
      settleWaiters.push({ resolve, reject });
      checkSettled();
    });
  }

  // --- Frames ----------------------------------------------------------------------------

  function onFrame(header, bytes) {
    const req = sent.get(header.id);
    answered(header.id);
    const w = header.width, h = header.height;
    if (header.id > displayedId && bytes.length === w * h) {
      const level = typeof header.level === 'number' ? header.level : req ? req.level : 0;
      show(bytes, w, h);
      displayedId = header.id;
      lastFrame = { id: header.id, width: w, height: h, level,
        window: Array.isArray(header.window) ? header.window.slice() : null, ms: header.ms };
      if (level === 0 && req) {
        lastFull = { id: header.id, width: w, height: h, window: lastFrame.window,
          version: req.version };
        onFullFrame(req);
      }
      tickFps();
      el.ms.textContent = (typeof header.ms === 'number' ? forPeople(header.ms, 3) : '?') +
        ' ms' + (level > 0 ? ' (level ' + level + ')' : '');
      el.sizeReadout.textContent = w + ' \u00d7 ' + h + ' px, ' +
        forPeople(view.ps) + lengthUnit() + ' per px';
      if (!el.status.classList.contains('error') || level === 0) setStatus('connected');
    } else if (bytes.length !== w * h) {
      setStatus('frame ' + header.id + ': ' + bytes.length + ' bytes for ' + w + ' x ' + h,
        true);
    }
    schedule();
    checkSettled();
  }

  function show(bytes, w, h) {
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
      imageData = null;
      layout();
      updateOrientation();
    }
    if (!imageData || imageData.width !== w || imageData.height !== h)
      imageData = ctx.createImageData(w, h);
    const rgba = imageData.data;
    const lut = colourTable(el.colormap ? el.colormap.value : 'gray');
    for (let i = 0, j = 0; i < bytes.length; ++i, j += 4) {
      const k = 3 * bytes[i];
      rgba[j] = lut[k]; rgba[j + 1] = lut[k + 1]; rgba[j + 2] = lut[k + 2]; rgba[j + 3] = 255;
    }
    ctx.putImageData(imageData, 0, 0);
    displayed = bytes;
  }

  // Display colour maps of the grey levels (the frame itself, the saved PNG and the command
  // stay grey radiographs): 256 RGB entries, piecewise linear between control points.
  const colourMaps = {
    gray: [[0, 0, 0, 0], [1, 1, 1, 1]],
    hot: [[0, 0, 0, 0], [0.4, 1, 0, 0], [0.8, 1, 1, 0], [1, 1, 1, 1]],
    bone: [[0, 0, 0, 0], [0.375, 0.32, 0.32, 0.45], [0.75, 0.65, 0.78, 0.78], [1, 1, 1, 1]],
    cool: [[0, 0, 1, 1], [1, 1, 0, 1]],
    viridis: [[0, 0.267, 0.005, 0.329], [0.25, 0.229, 0.322, 0.546], [0.5, 0.128, 0.567, 0.551],
      [0.75, 0.369, 0.789, 0.383], [1, 0.993, 0.906, 0.144]],
  };
  const colourTables = {};
  function colourTable(name) {
    if (colourTables[name]) return colourTables[name];
    const pts = colourMaps[name] || colourMaps.gray, t = new Uint8Array(768);
    for (let g = 0; g < 256; ++g) {
      const x = g / 255;
      let k = 0;
      while (k + 2 < pts.length && x > pts[k + 1][0]) ++k;
      const [x0, ...a] = pts[k], [x1, ...b] = pts[k + 1], f = Math.min(1, Math.max(0, (x - x0) / (x1 - x0)));
      for (let c = 0; c < 3; ++c) t[3 * g + c] = Math.round(255 * (a[c] + f * (b[c] - a[c])));
    }
    return (colourTables[name] = t);
  }

  function onFullFrame(req) {
    const win = lastFull.window;
    if (win && req.window === 'auto') {
      if (!sliderRangeSet) setSliderRange(win[0], win[1]);
      if (windowSetting === 'auto') setSliders(win[0], win[1]);
    }
    if (!isReady) {
      isReady = true;
      for (const b of [el.save, el.copy, el.lo, el.hi]) b.disabled = false;
      resolveReady(lastFrame);
    }
  }

  function tickFps(noFrame) {
    const now = performance.now();
    if (!noFrame) frameTimes.push(now);
    while (frameTimes.length > 0 && frameTimes[0] < now - 1000) frameTimes.shift();
    el.fps.textContent = frameTimes.length + ' fps';
  }

  // --- Window controls -------------------------------------------------------------------

  // A span around the auto window: half its width below and above.
  function setSliderRange(lo, hi) {
    const s = hi > lo ? hi - lo : Math.max(Math.abs(hi), 1);
    const min = lo - 0.5 * s, max = hi + 0.5 * s;
    for (const r of [el.lo, el.hi]) { r.min = String(min); r.max = String(max); }
    sliderRangeSet = true;
  }

  function widenSliderRange(lo, hi) {
    const min = Number(el.lo.min), max = Number(el.lo.max);
    if (!sliderRangeSet) { setSliderRange(lo, hi); return; }
    if (lo < min || hi > max) {
      const s = hi - lo;
      const nmin = Math.min(min, lo - 0.25 * s), nmax = Math.max(max, hi + 0.25 * s);
      for (const r of [el.lo, el.hi]) { r.min = String(nmin); r.max = String(nmax); }
    }
  }

  function setSliders(lo, hi) {
    widenSliderRange(lo, hi);
    el.lo.value = String(lo);
    el.hi.value = String(hi);
    el.loValue.textContent = forPeople(lo);
    el.hiValue.textContent = forPeople(hi);
  }

  function setWindow(lo, hi, fromPreset) {
    if (!(hi > lo) || !Number.isFinite(lo) || !Number.isFinite(hi)) return;
    if (!fromPreset) el.preset.value = 'custom';
    if (Array.isArray(windowSetting) && windowSetting[0] === lo && windowSetting[1] === hi) return;
    windowSetting = [lo, hi];
    setSliders(lo, hi);
    changed();
  }

  function onSlider(which) {
    let lo = el.lo.valueAsNumber, hi = el.hi.valueAsNumber;
    if (!Number.isFinite(lo) || !Number.isFinite(hi)) return;
    if (!(hi > lo)) {
      const eps = (Number(el.lo.max) - Number(el.lo.min)) / 1000 || 1e-6;
      if (which === 'hi') lo = hi - eps; else hi = lo + eps;
    }
    setWindow(lo, hi, false);
  }

  function onPreset() {
    const v = el.preset.value;
    if (v === 'auto') {
      windowSetting = 'auto';
      changed();
    } else if (v === 'custom') {
      const w = concreteWindow();
      if (Array.isArray(w)) setWindow(w[0], w[1], true);
    } else {
      const p = info.presets[Number(v)];
      if (p && Array.isArray(p.window)) setWindow(p.window[0], p.window[1], true);
    }
  }

  // --- Orientation readout ---------------------------------------------------------------

  // Lengths are in mm where the volume is a patient's (the server labels its directions), in
  // the volume's own world units otherwise.
  function lengthUnit() { return info && info.labels ? ' mm' : ''; }

  function updateOrientation() {
    if (!view) return;
    const r = cross(view.d, view.u);
    drawTriad(r);
    const vec = (v) => '(' + v.map((x) => forPeople(x)).join(', ') + ')';
    el.viewReadout.textContent = 'view ' + vec(view.d) + ', up ' + vec(view.u) + ', centre ' +
      vec(view.c) + lengthUnit();
    const show = info && info.labels;
    const labels = edgeLabels(view.d, view.u);
    for (const k of ['top', 'bottom', 'left', 'right']) {
      el.labels[k].textContent = show ? labels[k] : '';
      el.labels[k].hidden = !show;
    }
  }

  function drawTriad(r) {
    const g = triad.getContext('2d');
    const W = triad.width, H = triad.height, cx = W / 2, cy = H / 2, len = W * 0.34;
    g.clearRect(0, 0, W, H);
    g.fillStyle = 'rgba(0, 0, 0, 0.45)';
    g.beginPath();
    g.arc(cx, cy, W / 2 - 1, 0, 2 * Math.PI);
    g.fill();
    const colours = ['#ff5a5a', '#5ad75a', '#5a9aff'];
    const names = info && info.labels ? ['x L', 'y P', 'z S'] : ['x', 'y', 'z'];
    const axes = [0, 1, 2].map((k) => {
      const e = [0, 0, 0];
      e[k] = 1;
      return { k, sx: dot(e, r), sy: dot(e, view.u), depth: dot(e, view.d) };
    });
    axes.sort((a, b) => b.depth - a.depth);  // farthest first; rays go along +d, away from us
    g.lineWidth = 2;
    g.font = '11px sans-serif';
    g.textAlign = 'center';
    g.textBaseline = 'middle';
    for (const a of axes) {
      const x = cx + len * a.sx, y = cy - len * a.sy;
      g.globalAlpha = a.depth > 0.05 ? 0.5 : 1;  // pointing into the screen: dimmer
      g.strokeStyle = colours[a.k];
      g.fillStyle = colours[a.k];
      g.setLineDash(a.depth > 0.05 ? [3, 2] : []);
      g.beginPath();
      g.moveTo(cx, cy);
      g.lineTo(x, y);
      g.stroke();
      const n = Math.hypot(a.sx, a.sy);
      const tx = n > 1e-6 ? cx + (len + 10) * a.sx / Math.max(n, 0.35) : cx + 8;
      const ty = n > 1e-6 ? cy - (len + 10) * a.sy / Math.max(n, 0.35) : cy - 8;
      g.setLineDash([]);
      g.fillText(names[a.k], Math.min(W - 8, Math.max(8, tx)), Math.min(H - 6, Math.max(6, ty)));
    }
    g.globalAlpha = 1;
  }

  // --- Interaction -----------------------------------------------------------------------

  // Pointer movement in image pixels (the canvas may be drawn scaled).
  function imageDelta(e) {
    const rect = canvas.getBoundingClientRect();
    const sx = rect.width > 0 ? canvas.width / rect.width : 1;
    const sy = rect.height > 0 ? canvas.height / rect.height : 1;
    const dx = (e.clientX - drag.x) * sx, dy = (e.clientY - drag.y) * sy;
    drag.x = e.clientX;
    drag.y = e.clientY;
    return { dx, dy };
  }

  canvas.addEventListener('contextmenu', (e) => e.preventDefault());

  canvas.addEventListener('pointerdown', (e) => {
    if (!view || drag) return;
    e.preventDefault();
    canvas.focus({ preventScroll: true });
    let mode = 'rotate';
    if (e.ctrlKey || e.altKey) mode = 'window';
    else if (e.shiftKey || e.button === 2 || e.button === 1) mode = 'pan';
    else if (e.button !== 0) return;
    if (mode === 'window' && !Array.isArray(concreteWindow())) return;
    drag = { mode, x: e.clientX, y: e.clientY, pointerId: e.pointerId };
    if (mode === 'window') {
      const w = concreteWindow();
      drag.width = w[1] - w[0];
      drag.level = (w[0] + w[1]) / 2;
    }
    try { canvas.setPointerCapture(e.pointerId); } catch (err) { /* not capturable */ }
  });

  canvas.addEventListener('pointermove', (e) => {
    if (!drag || e.pointerId !== drag.pointerId) return;
    const { dx, dy } = imageDelta(e);
    if (dx === 0 && dy === 0) return;
    startActive();
    if (drag.mode === 'rotate') {
      setView(rotateView(view, dx, dy, info.center));
    } else if (drag.mode === 'pan') {
      setView(panView(view, dx, dy));
    } else {
      // Horizontal: width (right widens), vertical: level (up raises)
      drag.width = Math.max(drag.width * Math.exp((2 * dx) / canvas.width), 1e-12);
      drag.level -= (dy * drag.width) / canvas.height;
      setWindow(drag.level - drag.width / 2, drag.level + drag.width / 2, false);
    }
  });

  function endDrag(e) {
    if (!drag || e.pointerId !== drag.pointerId) return;
    drag = null;
    try { canvas.releasePointerCapture(e.pointerId); } catch (err) { /* released */ }
    active = true;  // so that stopActive schedules the full frame
    stopActive();
  }
  canvas.addEventListener('pointerup', endDrag);
  canvas.addEventListener('pointercancel', endDrag);

  canvas.addEventListener('wheel', (e) => {
    if (!view) return;
    e.preventDefault();
    const perNotch = e.deltaMode === 1 ? 3 : e.deltaMode === 2 ? 1 : 100;
    const notches = Math.max(-10, Math.min(10, e.deltaY / perNotch));
    if (notches === 0) return;
    startActive();
    setView({ d: view.d, u: view.u, c: view.c, ps: view.ps * Math.pow(1.1, notches) });
  }, { passive: false });

  canvas.addEventListener('dblclick', (e) => {
    if (!info) return;
    e.preventDefault();
    setView(defaultView());
  });

  document.addEventListener('keydown', (e) => {
    if (!view || e.ctrlKey || e.metaKey || e.altKey) return;
    const t = e.target;
    if (t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.tagName === 'SELECT')) return;
    const k = '123456'.indexOf(e.key);
    if (k >= 0 && e.key.length === 1) {
      const a = axisView(k);
      setView({ d: a.d, u: a.u, c: view.c, ps: view.ps });
      e.preventDefault();
    } else if (e.key === 'r' || e.key === 'R') {
      setView(defaultView());
      e.preventDefault();
    }
  });

  el.lo.addEventListener('input', () => onSlider('lo'));
  el.hi.addEventListener('input', () => onSlider('hi'));
  el.lo.addEventListener('change', () => onSlider('lo'));
  el.hi.addEventListener('change', () => onSlider('hi'));
  el.preset.addEventListener('change', onPreset);
  el.invert.addEventListener('change', changed);
  el.colormap.addEventListener('change', () => { if (displayed) show(displayed, lastFrame.width, lastFrame.height); });
  el.accuracy.addEventListener('change', changed);
  el.filter.addEventListener('change', () => {
    el.cutoff.disabled = !el.filter.value;
    el.gain.disabled = el.filter.value !== 'highboost';
    changed();
  });
  el.cutoff.addEventListener('change', changed);
  el.depthcue.addEventListener('change', () => {
    el.cue.disabled = !el.depthcue.checked;
    changed();
  });
  el.shading.addEventListener('change', () => {
    el.light.disabled = el.ambient.disabled = !el.shading.checked;
    changed();
  });
  for (const e of [el.cue, el.ambient]) {
    e.addEventListener('input', changed);
    e.addEventListener('change', changed);
  }
  el.light.addEventListener('change', changed);
  el.gain.addEventListener('change', changed);
  el.resolution.addEventListener('change', () => {
    if (!info) return;
    resize(chosenSize());
    layout();
  });

  // --- Layout: the image takes the space the window gives it ------------------------------

  // The space for the image, in CSS pixels (the stage's border taken off).
  function space() {
    return { w: Math.max(1, stageArea.clientWidth - 2), h: Math.max(1, stageArea.clientHeight - 2) };
  }

  // The frame size the resolution choice asks for; 'fit': the space in device pixels.
  function chosenSize() {
    if (el.resolution.value !== 'fit')
      return sizeFor(el.resolution.value, info.default_width, info.default_height, info.max_size);
    const s = space(), dpr = window.devicePixelRatio || 1;
    return fitSize(s.w * dpr, s.h * dpr, info.default_width, info.default_height, info.max_size);
  }

  // A new frame size, the same field of view in more or fewer pixels.
  function resize(next) {
    if (next.w === size.w && next.h === size.h) return;
    const old = Math.max(size.w, size.h);
    size = next;
    if (view) setView({ d: view.d, u: view.u, c: view.c, ps: (view.ps * old) / Math.max(size.w, size.h) });
  }

  // Scales the displayed frame to the space; with 'fit', asks for frames of the new size
  // (previews while the window is being resized, then a full frame).
  function layout() {
    const s = space();
    const shown = displaySize(canvas.width, canvas.height, s.w, s.h);
    canvas.style.width = shown.w + 'px';
    canvas.style.height = shown.h + 'px';
    const t = Math.max(40, Math.min(96, Math.round(0.3 * Math.min(shown.w, shown.h)))) + 'px';
    triad.style.width = t;
    triad.style.height = t;
    if (info && view && el.resolution.value === 'fit') {
      const next = chosenSize();
      if (next.w !== size.w || next.h !== size.h) {
        startActive();
        resize(next);
      }
    }
  }

  if (typeof ResizeObserver === 'function') new ResizeObserver(() => layout()).observe(stageArea);
  window.addEventListener('resize', () => layout());

  el.copy.addEventListener('click', () => {
    let text;
    try {
      text = command();
    } catch (e) {
      setStatus(e.message, true);
      return;
    }
    el.command.value = text;
    el.command.select();
    if (navigator.clipboard && navigator.clipboard.writeText)
      navigator.clipboard.writeText(text).catch(() => { /* the field has it */ });
  });

  el.save.addEventListener('click', () => {
    if (!ws || ws.readyState !== WebSocket.OPEN || !view) return;
    let fields;
    try {
      fields = viewFields(concreteWindow());
    } catch (e) {
      setStatus(e.message, true);
      return;
    }
    const id = nextId++;
    saves.set(id, true);
    setTimeout(() => {
      if (saves.delete(id)) {
        sent.delete(id);
        setStatus('no answer from the server for the PNG', true);
        schedule();
      }
    }, 2 * REPLY_TIMEOUT_MS);
    sent.set(id, { type: 'save', level: 0, version });
    ws.send(JSON.stringify(Object.assign({ type: 'save', id, level: 0 }, fields)));
    setStatus('saving\u2026');
  });

  function onPng(header, bytes) {
    answered(header.id);
    saves.delete(header.id);
    if (typeof header.bytes === 'number' && header.bytes !== bytes.length)
      setStatus('PNG of ' + bytes.length + ' bytes, announced ' + header.bytes, true);
    const url = URL.createObjectURL(new Blob([bytes], { type: 'image/png' }));
    const a = document.createElement('a');
    a.href = url;
    a.download = 'fvr-view.png';
    a.style.display = 'none';
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60000);
    setStatus('saved fvr-view.png');
    schedule();
    checkSettled();
  }

  function onError(msg) {
    const id = typeof msg.id === 'number' ? msg.id : 0;
    let req = sent.get(id);
    // An error the server could not tie to a request (id 0) answers the newest one we sent
    if (!req && sent.size > 0) {
      const newest = Math.max.apply(null, Array.from(sent.keys()));
      req = sent.get(newest);
      if (req) msg = Object.assign({}, msg, { id: newest });
    }
    setStatus('error: ' + (msg.message || 'unknown'), true);
    if (req) {
      answered(msg.id);
      saves.delete(msg.id);
      if (req.type === 'render' && req.level === 0) {
        fullErrorVersion = req.version;
        if (!isReady) rejectReady(new Error(msg.message || 'render failed'));
      }
    }
    schedule();
    checkSettled();
  }

  // --- Connection ------------------------------------------------------------------------

  function onInfo(msg) {
    info = msg;
    const dw = Number(info.default_width) || 256, dh = Number(info.default_height) || dw;
    info.default_width = dw;
    info.default_height = dh;
    info.center = Array.isArray(info.center) ? info.center.map(Number) : [0, 0, 0];
    info.presets = Array.isArray(info.presets) ? info.presets : [];
    size = chosenSize();
    for (const r of el.resolution.options) {
      if (r.value !== 'default' && info.max_size && Number(r.value) > info.max_size) r.disabled = true;
      if (r.value === 'default') r.textContent = 'default (' + dw + ' \u00d7 ' + dh + ')';
    }
    el.preset.querySelectorAll('option.preset').forEach((o) => o.remove());
    const custom = el.preset.querySelector('option[value="custom"]');
    info.presets.forEach((p, i) => {
      const o = document.createElement('option');
      o.value = String(i);
      o.className = 'preset';
      o.textContent = p.name || 'preset ' + (i + 1);
      el.preset.insertBefore(o, custom);
    });
    if (Array.isArray(info.spacing) && info.spacing.length === 3) {
      const minSpacing = Math.min.apply(null, info.spacing.map(Number));
      if (minSpacing > 0) el.cutoff.value = String(1 / (8 * minSpacing));  // as fvr render's default
    }
    el.source.textContent = info.source ? 'fvr render ' + info.source : '';
    el.source.title = el.source.textContent;
    view = defaultView();
    setStatus('connected');
    changed();
  }

  function connect() {
    const token = new URLSearchParams(location.search).get('token') || '';
    const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host +
      '/ws?token=' + encodeURIComponent(token);
    ws = new WebSocket(url);
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => setStatus('connected, waiting for the volume\u2026');
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') {
        let msg;
        try {
          msg = JSON.parse(ev.data);
        } catch (e) {
          setStatus('the server sent a message that is not JSON', true);
          return;
        }
        if (msg.type === 'info') onInfo(msg);
        else if (msg.type === 'frame' || msg.type === 'png') pendingHeader = msg;
        else if (msg.type === 'error') onError(msg);
        return;
      }
      const header = pendingHeader;
      pendingHeader = null;
      if (!header) return;
      const bytes = new Uint8Array(ev.data);
      if (header.type === 'frame') onFrame(header, bytes);
      else onPng(header, bytes);
    };
    ws.onclose = () => {
      setStatus('disconnected from the server (reload the page when it runs again)', true);
      if (!isReady) rejectReady(new Error('the connection closed before the first frame'));
      inFlight = null;
      for (const w of settleWaiters.splice(0)) w.reject(new Error('disconnected'));
    };
  }

  ready.catch(() => { /* reported in the status line; tests await it themselves */ });

  window.fvrViewer = {
    ready,
    get lastFrame() { return lastFrame ? Object.assign({}, lastFrame) : null; },
    pixels: () => (displayed ? new Uint8Array(displayed) : new Uint8Array(0)),
    state,
    command,
    settled,   // resolves once the current state is displayed as a full frame
    info: () => info,
    math: pure,
  };

  setInterval(() => tickFps(true), 500);
  connect();
})();
