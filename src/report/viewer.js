// The viewer of taco's 3-D report (src/report/viewer.rs writes the data it reads).
// Plain WebGL 2, no library. Data scripts call taco.data(id, base64 of zlib bytes);
// catalog.js calls taco.catalog(object). <body data-state> is "drawn" once a pair is on
// screen (or "missing" when its map is not there), and tacoDrawMs holds the time from the
// pick to the drawn frame.
"use strict";

const taco = (() => {
  const waiting = new Map();
  const loads = new Map();
  let catalog = null;
  const el = (id) => document.getElementById(id);

  function script(src) {
    return new Promise((resolve, reject) => {
      const s = document.createElement("script");
      s.src = src.split("/").map(encodeURIComponent).join("/");
      s.onload = resolve;
      s.onerror = () => reject(new Error("cannot load " + src));
      document.head.appendChild(s);
    });
  }

  async function inflate(b64) {
    const bin = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const stream = new Blob([bin]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Response(stream).arrayBuffer();
  }

  function data(id, b64) {
    const w = waiting.get(id);
    if (w) {
      waiting.delete(id);
      inflate(b64).then(w.resolve, w.reject);
    }
  }

  // A data script's id is its file's path inside viewer/ (viewer.rs' VIEWER_DIR), without ".js".
  const dataId = (file) => file.replace(/^viewer\//, "").replace(/\.js$/, "");

  function load(file) {
    const id = dataId(file);
    if (!loads.has(id)) {
      loads.set(id, new Promise((resolve, reject) => {
        waiting.set(id, { resolve, reject });
        script(file).catch((e) => { waiting.delete(id); loads.delete(id); reject(e); });
      }));
    }
    return loads.get(id);
  }

  // --- decoding -----------------------------------------------------------------------
  // `faces`: the class's shared triangles (a faces record) when the mesh record has none.
  function decodeMesh(buf, faces) {
    const dv = new DataView(buf);
    const n = dv.getUint32(0, true), m = dv.getUint32(4, true);
    const min = [0, 1, 2].map((k) => dv.getFloat32(8 + 4 * k, true));
    const max = [0, 1, 2].map((k) => dv.getFloat32(20 + 4 * k, true));
    const q = new Uint16Array(buf.slice(32, 32 + 6 * n));
    const positions = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; i++) {
      const k = i % 3;
      positions[i] = min[k] + (q[i] / 65535) * (max[k] - min[k]);
    }
    const triangles = faces
      ? new Uint32Array(faces.slice(4, 4 + 12 * new DataView(faces).getUint32(0, true)))
      : new Uint32Array(buf.slice(32 + 6 * n, 32 + 6 * n + 12 * m));
    return { n, m, min, max, positions, triangles, normals: normals(positions, triangles), edges: null };
  }

  function decodeMap(buf) {
    const n = new DataView(buf).getUint32(0, true);
    return { n, image: new Uint32Array(buf.slice(4, 4 + 4 * n)), error: new Uint8Array(buf.slice(4 + 4 * n, 4 + 5 * n)) };
  }

  function normals(p, t) {
    const out = new Float32Array(p.length);
    for (let f = 0; f < t.length; f += 3) {
      const a = 3 * t[f], b = 3 * t[f + 1], c = 3 * t[f + 2];
      const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
      const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
      const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      for (const i of [a, b, c]) { out[i] += nx; out[i + 1] += ny; out[i + 2] += nz; }
    }
    for (let i = 0; i < out.length; i += 3) {
      const l = Math.hypot(out[i], out[i + 1], out[i + 2]) || 1;
      out[i] /= l; out[i + 1] /= l; out[i + 2] /= l;
    }
    return out;
  }

  function edgesOf(mesh) {
    if (!mesh.edges) {
      const seen = new Set(), list = [];
      const t = mesh.triangles;
      for (let f = 0; f < t.length; f += 3) {
        for (let k = 0; k < 3; k++) {
          const a = t[f + k], b = t[f + (k + 1) % 3];
          const key = a < b ? a * mesh.n + b : b * mesh.n + a;
          if (!seen.has(key)) { seen.add(key); list.push(a, b); }
        }
      }
      mesh.edges = new Uint32Array(list);
    }
    return mesh.edges;
  }

  // --- colours (render::Pattern's formula) ---------------------------------------------
  function patternColour(pat, x, y, z, out, o) {
    const p = [x, y, z];
    let parity = 0;
    for (let k = 0; k < 3; k++) parity += Math.floor(p[k] / pat.cell);
    const factor = ((parity % 2) + 2) % 2 === 0 ? 1.0 : 0.45;
    for (let k = 0; k < 3; k++) {
      const t = pat.extent[k] > 0 ? Math.min(1, Math.max(0, (p[k] - pat.min[k]) / pat.extent[k])) : 0.5;
      out[o + k] = (0.25 + 0.75 * t) * factor;
    }
  }

  // The stops of plotters' ViridisRGB, which draws errors_*.png.
  const VIRIDIS = [[68, 1, 84], [70, 50, 127], [54, 92, 141], [39, 127, 143], [31, 162, 136],
    [74, 194, 110], [160, 219, 57], [254, 232, 37]];
  function viridis(t, out, o) {
    const x = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
    const i = Math.min(VIRIDIS.length - 2, Math.floor(x)), f = x - i;
    for (let k = 0; k < 3; k++) out[o + k] = (VIRIDIS[i][k] * (1 - f) + VIRIDIS[i + 1][k] * f) / 255;
  }

  const GREY = [0.8, 0.82, 0.86];

  // --- drawing --------------------------------------------------------------------------
  const VS = `#version 300 es
    in vec3 position; in vec3 normal; in vec3 colour;
    uniform mat4 view; uniform vec3 light;
    out vec3 shade;
    void main() {
      gl_Position = view * vec4(position, 1.0);
      float l = 0.35 + 0.65 * abs(dot(normalize(normal), light));
      shade = colour * l;
    }`;
  const FS = `#version 300 es
    precision mediump float;
    in vec3 shade; uniform vec4 flat_colour; out vec4 frag;
    void main() { frag = flat_colour.a > 0.0 ? vec4(flat_colour.rgb, 1.0) : vec4(shade, 1.0); }`;

  class View {
    constructor(canvas) {
      const gl = canvas.getContext("webgl2", { preserveDrawingBuffer: true, antialias: true });
      if (!gl) throw new Error("this browser has no WebGL 2");
      this.gl = gl;
      const sh = (type, src) => {
        const s = gl.createShader(type);
        gl.shaderSource(s, src);
        gl.compileShader(s);
        if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
        return s;
      };
      const prog = gl.createProgram();
      gl.attachShader(prog, sh(gl.VERTEX_SHADER, VS));
      gl.attachShader(prog, sh(gl.FRAGMENT_SHADER, FS));
      gl.linkProgram(prog);
      if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
      this.prog = prog;
      this.buffers = {};
      this.mesh = null;
    }
    buffer(name, data, target) {
      const gl = this.gl;
      if (this.buffers[name]) gl.deleteBuffer(this.buffers[name]);
      const b = gl.createBuffer();
      gl.bindBuffer(target || gl.ARRAY_BUFFER, b);
      gl.bufferData(target || gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      this.buffers[name] = b;
    }
    set(mesh, colours) {
      const gl = this.gl;
      if (this.mesh !== mesh) {
        this.mesh = mesh;
        this.buffer("position", mesh.positions);
        this.buffer("normal", mesh.normals);
        this.buffer("index", mesh.triangles, gl.ELEMENT_ARRAY_BUFFER);
        this.edgeCount = 0;
      }
      this.buffer("colour", colours);
    }
    clear() {
      this.mesh = null;
      const gl = this.gl;
      gl.clearColor(1, 1, 1, 1);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    }
    draw(camera, wireframe) {
      const gl = this.gl, m = this.mesh;
      gl.viewport(0, 0, gl.canvas.width, gl.canvas.height);
      gl.clearColor(1, 1, 1, 1);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      if (!m) return;
      gl.useProgram(this.prog);
      gl.enable(gl.DEPTH_TEST);
      const attr = (name, size) => {
        const loc = gl.getAttribLocation(this.prog, name);
        gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers[name]);
        gl.enableVertexAttribArray(loc);
        gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
      };
      attr("position", 3); attr("normal", 3); attr("colour", 3);
      const c = camera.basis(m, gl.canvas.width / gl.canvas.height);
      gl.uniformMatrix4fv(gl.getUniformLocation(this.prog, "view"), false, c.matrix);
      gl.uniform3fv(gl.getUniformLocation(this.prog, "light"), c.light);
      const flat = gl.getUniformLocation(this.prog, "flat_colour");
      gl.uniform4f(flat, 0, 0, 0, 0);
      gl.enable(gl.POLYGON_OFFSET_FILL);
      gl.polygonOffset(1, 1);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.buffers.index);
      gl.drawElements(gl.TRIANGLES, m.triangles.length, gl.UNSIGNED_INT, 0);
      gl.disable(gl.POLYGON_OFFSET_FILL);
      if (wireframe) {
        if (!this.edgeCount) {
          const e = edgesOf(m);
          this.buffer("edges", e, gl.ELEMENT_ARRAY_BUFFER);
          this.edgeCount = e.length;
        }
        gl.uniform4f(flat, 0.15, 0.17, 0.22, 1);
        gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.buffers.edges);
        gl.drawElements(gl.LINES, this.edgeCount, gl.UNSIGNED_INT, 0);
      }
    }
  }

  // One camera for both views: turned about z (up), raised, zoomed; each view centres its
  // own mesh and both use the larger of the two bbox diagonals for scale.
  const camera = {
    yaw: 0, pitch: 15, zoom: 1, diagonal: 1,
    basis(m, aspect) {
      const r = Math.PI / 180;
      const h = [Math.cos(this.yaw * r), Math.sin(this.yaw * r), 0];
      const ce = Math.cos(this.pitch * r), se = Math.sin(this.pitch * r);
      const back = [ce * h[0], ce * h[1], se];
      const fwd = back.map((x) => -x);
      let right = [fwd[1], -fwd[0], 0];
      const rl = Math.hypot(right[0], right[1]) || 1;
      right = right.map((x) => x / rl);
      const up = [right[1] * fwd[2] - right[2] * fwd[1], right[2] * fwd[0] - right[0] * fwd[2], right[0] * fwd[1] - right[1] * fwd[0]];
      const centre = [0, 1, 2].map((k) => 0.5 * (m.min[k] + m.max[k]));
      const half = 0.55 * this.diagonal / this.zoom;
      const sx = 1 / (half * aspect), sy = 1 / half, sz = 1 / this.diagonal;
      const rows = [right.map((x) => x * sx), up.map((x) => x * sy), fwd.map((x) => x * sz)];
      const t = rows.map((row) => -(row[0] * centre[0] + row[1] * centre[1] + row[2] * centre[2]));
      const matrix = new Float32Array([
        rows[0][0], rows[1][0], rows[2][0], 0,
        rows[0][1], rows[1][1], rows[2][1], 0,
        rows[0][2], rows[1][2], rows[2][2], 0,
        t[0], t[1], t[2], 1]);
      const light = [0, 1, 2].map((k) => back[k] + 0.6 * up[k] - 0.4 * right[k]);
      const ll = Math.hypot(...light);
      return { matrix, light: light.map((x) => x / ll) };
    },
  };

  // --- the page -------------------------------------------------------------------------
  let views = null;
  let shown = null;
  let picked = 0;

  function options(select, values, labels) {
    select.innerHTML = "";
    values.forEach((v, i) => {
      const o = document.createElement("option");
      o.value = v;
      o.textContent = labels ? labels[i] : v;
      select.appendChild(o);
    });
  }

  function fillPairs() {
    const c = catalog.classes.find((x) => x.name === el("class").value);
    options(el("pair"), c.pairs.map((p) => p.join("/")), c.pairs.map((p) => p[0] + " → " + p[1]));
  }

  async function mesh(dataset, name) {
    const s = catalog.shapes[dataset + "/" + name];
    if (!s || !s.file) throw new Error((s && s.missing) || name + ": not in this report");
    const id = dataId(s.file);
    const cached = loads.get(id + "#decoded");
    if (cached) return cached;
    const p = Promise.all([load(s.file), s.faces ? load(s.faces) : null])
      .then(([buf, faces]) => decodeMesh(buf, faces));
    loads.set(id + "#decoded", p);
    // A failed load is not kept (`load` forgets it too): picking the shape again tries again.
    p.catch(() => loads.delete(id + "#decoded"));
    return p;
  }

  async function show() {
    const started = performance.now();
    const ticket = ++picked;
    document.body.dataset.state = "loading";
    const [a, b] = el("pair").value.split("/");
    const dataset = el("dataset").value, method = el("method").value;
    const colouring = el("colouring").value;
    el("status").textContent = "loading " + dataset + " " + a + " → " + b + " …";
    el("missing-a").textContent = "";
    el("missing-b").textContent = "";
    el("caption-a").textContent = "A: " + a + " (" + dataset + ", " + method + ")";
    el("caption-b").textContent = "B: " + b;
    const key = method + "/" + dataset + "/" + a + "/" + b;
    const entry = catalog.maps[key];
    // Each panel says why it is missing; the other is drawn all the same.
    let meshA = null, meshB = null, map = null, why = null, whyB = null;
    const reason = (e) => String((e && e.message) || e);
    const [sideA, sideB] = catalog.sides[dataset] || [];
    const [ra, rb] = await Promise.allSettled([mesh(sideA, a), mesh(sideB, b)]);
    if (ticket !== picked) return;
    if (rb.status === "fulfilled") meshB = rb.value; else whyB = reason(rb.reason);
    if (ra.status === "fulfilled") {
      meshA = ra.value;
      try {
        if (!entry || !entry.file) why = (entry && entry.missing) || "no map " + key;
        else map = decodeMap(await load(entry.file));
        if (map && map.n !== meshA.n) { why = "the map has " + map.n + " entries, A has " + meshA.n + " vertices"; map = null; }
      } catch (e) {
        why = reason(e);
      }
    } else why = reason(ra.reason);
    if (ticket !== picked) return;
    if (!why && map && !meshB && colouring === "transfer") why = "the transfer's colours are B's, and B is missing";
    const pat = catalog.patterns[b];
    if (meshB) {
      const cb = new Float32Array(3 * meshB.n);
      for (let v = 0; v < meshB.n; v++) {
        if (colouring === "transfer" && pat) patternColour(pat, meshB.positions[3 * v], meshB.positions[3 * v + 1], meshB.positions[3 * v + 2], cb, 3 * v);
        else cb.set(GREY, 3 * v);
      }
      views[1].set(meshB, cb);
    } else views[1].clear();
    if (meshA && map) {
      const ca = new Float32Array(3 * meshA.n);
      for (let v = 0; v < meshA.n; v++) {
        const y = map.image[v];
        if (colouring === "transfer" && pat && meshB) patternColour(pat, meshB.positions[3 * y], meshB.positions[3 * y + 1], meshB.positions[3 * y + 2], ca, 3 * v);
        else if (colouring === "error" && map.error[v] !== 255) viridis(map.error[v] / 254, ca, 3 * v);
        else ca.set(GREY, 3 * v);
      }
      views[0].set(meshA, ca);
    } else views[0].clear();
    const dA = meshA ? Math.hypot(...[0, 1, 2].map((k) => meshA.max[k] - meshA.min[k])) : 0;
    const dB = meshB ? Math.hypot(...[0, 1, 2].map((k) => meshB.max[k] - meshB.min[k])) : 0;
    camera.diagonal = Math.max(dA, dB) || 1;
    if (!shown || shown.pair !== el("pair").value) {
      const m = meshA || meshB;
      // From the side of the thinner horizontal axis, turned by 25°, as the stills.
      camera.yaw = m && (m.max[0] - m.min[0]) <= (m.max[1] - m.min[1]) ? 180 - 25 : 270 + 25;
      camera.pitch = 15;
      camera.zoom = 1;
    }
    shown = { pair: el("pair").value };
    redraw();
    if (why || whyB) {
      if (why) el("missing-a").textContent = "missing: " + why;
      if (whyB) el("missing-b").textContent = "missing: " + whyB;
      el("status").textContent = !meshA ? "A is missing: " + why : why ? "A's colouring is missing: " + why : "B is missing: " + whyB;
      document.body.dataset.state = "missing";
    } else {
      window.tacoDrawMs = performance.now() - started;
      el("status").textContent = dataset + " " + a + " (" + meshA.n + " vertices) → " + b + " (" + meshB.n + " vertices), drawn in " + Math.round(window.tacoDrawMs) + " ms";
      document.body.dataset.state = "drawn";
    }
  }

  function redraw() {
    const wire = el("wireframe").checked;
    for (const v of views) v.draw(camera, wire);
  }

  function controls() {
    let drag = null;
    for (const id of ["canvas-a", "canvas-b"]) {
      const c = el(id);
      c.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; c.setPointerCapture(e.pointerId); });
      c.addEventListener("pointermove", (e) => {
        if (!drag) return;
        camera.yaw -= 0.4 * (e.clientX - drag[0]);
        camera.pitch = Math.max(-89, Math.min(89, camera.pitch + 0.4 * (e.clientY - drag[1])));
        drag = [e.clientX, e.clientY];
        redraw();
      });
      c.addEventListener("pointerup", () => { drag = null; });
      c.addEventListener("wheel", (e) => { e.preventDefault(); camera.zoom *= Math.exp(-0.001 * e.deltaY); redraw(); }, { passive: false });
    }
    el("class").addEventListener("change", () => { fillPairs(); show(); });
    for (const id of ["pair", "dataset", "method", "colouring"]) el(id).addEventListener("change", show);
    el("wireframe").addEventListener("change", redraw);
  }

  function start(c) {
    catalog = c;
    el("error-scale").textContent = String(catalog.error_scale);
    if (!catalog.classes.length) {
      el("status").textContent = "no pairs to show (a build without identity classes)";
      document.body.dataset.state = "empty";
      return;
    }
    try {
      views = [new View(el("canvas-a")), new View(el("canvas-b"))];
    } catch (e) {
      el("status").textContent = "cannot draw: " + e.message;
      document.body.dataset.state = "no-webgl";
      return;
    }
    options(el("class"), catalog.classes.map((x) => x.name));
    options(el("dataset"), catalog.datasets, catalog.datasets.map((d) => d.toUpperCase()));
    options(el("method"), catalog.methods);
    // A link may pick the view: index.html#class=C&pair=A/B&dataset=D&method=M&colouring=X.
    const want = new URLSearchParams(location.hash.slice(1));
    const choose = (id) => {
      const v = want.get(id);
      if (v !== null && [...el(id).options].some((o) => o.value === v)) el(id).value = v;
    };
    choose("class");
    fillPairs();
    ["pair", "dataset", "method", "colouring"].forEach(choose);
    controls();
    show();
  }

  script("viewer/catalog.js").catch((e) => {
    el("status").textContent = "the viewer's data is missing (" + e.message + "): run `taco report`";
    document.body.dataset.state = "no-data";
  });

  return { data, catalog: start, show };
})();
