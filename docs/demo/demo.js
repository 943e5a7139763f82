// demo.js: the paste-box page's ray marcher around a pasted `sdf`.
//
// The pasted snippet (BRIEF §5) goes between the page's own uniforms and
// helpers and its marcher, in one fragment shader written so that it is
// GLSL ES 1.00 and 3.00 at once: in WebGL 2 Three.js's ShaderMaterial
// compiles it (as ES 3.00, with its own prefix); with ?webgl=1 the page
// compiles the same text itself on a raw WebGL 1 context (Three.js no
// longer drives WebGL 1).  The camera model and the shading are sdfc's
// (BRIEF §3 and the full shader of `sdfc --emit-glsl=full`), so a paste
// looks like `sdfc scene.sdf -o out.png` with the same camera.
//
// window.sdfcDemo is the page's API (the browser test drives it):
//   setCode(text), render() -> {ok, log}, setCamera(from, at, fov),
//   setView({background, light, lightColor, ambient, lipschitz, box}), log(),
//   camera(), mode ('webgl2'|'webgl1'),
//   canvas().
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const DEFAULT_SNIPPET = `// The snippet of \`sdfc --emit-glsl sphere.sdf\` goes here:
// a float sdf(vec3 p), and vec3 sdfColor(vec3 p) when the scene has colours.
float sdf(vec3 p) {
    return length(p) - 1.0;
}
`;

// ---- settings from the URL ---------------------------------------------

const params = new URLSearchParams(location.search);

function vecParam(name, fallback) {
  const v = params.get(name);
  if (!v) return fallback.slice();
  const parts = v.split(',').map(Number);
  return parts.length === fallback.length && parts.every(Number.isFinite) ? parts : fallback.slice();
}

// box=x0,y0,z0,x1,y1,z1: the scene's bounds (rays start where they enter)
function boxParam(v) {
  const n = v.split(',').map(Number);
  return n.length === 6 && n.every(Number.isFinite) ? [n.slice(0, 3), n.slice(3)] : null;
}

function numParam(name, fallback) {
  const v = Number(params.get(name));
  return params.has(name) && Number.isFinite(v) ? v : fallback;
}

// The defaults of sdfc (docs/language.md): camera, light, background.
const view = {
  from: vecParam('from', [0, 1, 5]),
  at: vecParam('at', [0, 0, 0]),
  fov: numParam('fov', 45),
  background: vecParam('bg', [0.7, 0.8, 1.0]),
  light: vecParam('light', [-1, -2, -1]),
  lightColor: vecParam('lightcolor', [1, 1, 1]),
  ambient: vecParam('ambient', [0.08, 0.09, 0.11]),
  lipschitz: Math.max(1, numParam('lipschitz', 1)),
  box: params.has('box') ? boxParam(params.get('box')) : null,
};
const mode = params.get('webgl') === '1' ? 'webgl1' : 'webgl2';
const fixedSize = (params.get('size') || '').match(/^(\d+)x(\d+)$/);

// ---- the fragment shader ----------------------------------------------

// The page's own names: a snippet must not clash with them (BRIEF §5).
const PAGE_HEAD = `
uniform vec2 uResolution;
uniform vec3 uFrom;
uniform vec3 uAt;
uniform vec3 uForward;   // the camera's basis, computed in double as sdfc does
uniform vec3 uRight;
uniform vec3 uUp;
uniform float uTanHalfFov;
uniform vec3 uBackground;
uniform vec3 uLightDir;
uniform vec3 uLightColor;
uniform vec3 uAmbient;
uniform float uInvLipschitz;
uniform float uClip;
uniform vec3 uBoxLo;
uniform vec3 uBoxHi;

#define PI 3.14159265358979
float sdSphere(vec3 p, float r) { return length(p) - r; }
float opUnion(float a, float b) { return min(a, b); }
mat2 rotate(float a) { float c = cos(a), s = sin(a); return mat2(c, s, -s, c); }
`;

const PAGE_MARCHER = `
float map(vec3 p) { return sdf(p); }

vec3 albedo(vec3 p) {
#ifdef PAGE_HAS_COLOR
    return sdfColor(p);
#else
    return vec3(0.8);
#endif
}

// sdfc's marcher (src/render.c, docs/rendering.md), simplified: step by
// d / L; within half a pixel's footprint of a surface (the cone), plain
// steps on until d is below a hundredth of a pixel (a hit: the silhouette
// at the pixel centre) or grows past the cone again (the ray passes by);
// give up beyond MARCH_FAR or after MARCH_STEPS (64 more while refining).
const int MARCH_STEPS = 256;
const float MARCH_FAR = 100.0;
const float MARCH_EPS = 0.5;          // in pixel footprints
const float MARCH_REFINE = 0.01;      // in pixel footprints
const float MARCH_FLOOR = 1e-5;

// The gradient by central differences, facing the viewer.
vec3 mapNormal(vec3 p, float h, vec3 rd) {
    vec2 e = vec2(h, 0.0);
    vec3 g = vec3(map(p + e.xyy) - map(p - e.xyy),
                  map(p + e.yxy) - map(p - e.yxy),
                  map(p + e.yyx) - map(p - e.yyx));
    float l = length(g);
    vec3 n = l > 0.0 ? g / l : -rd;
    return dot(n, rd) > 0.0 ? -n : n;
}

float linearToSrgb(float c) {
    c = clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

void main() {
    // BRIEF section 3: gl_FragCoord is the pixel centre with y up
    vec2 fc = gl_FragCoord.xy;
    float x = (2.0 * fc.x / uResolution.x - 1.0) * (uResolution.x / uResolution.y) * uTanHalfFov;
    float y = (2.0 * fc.y / uResolution.y - 1.0) * uTanHalfFov;
    vec3 rd = normalize(uForward + x * uRight + y * uUp);
    float pixel = 2.0 * uTanHalfFov / uResolution.y;

    // a bounded scene's rays start where they enter its box (as sdfc's do)
    float t = 0.0;
    float tmax = MARCH_FAR;
    bool hit = false;
    bool inBox = true;
    if (uClip > 0.5) {
        vec3 pad = vec3(max(MARCH_EPS * pixel * MARCH_FAR, MARCH_FLOOR) * 2.0 + 1e-4);
        vec3 lo = uBoxLo - pad, hi = uBoxHi + pad;
        for (int k = 0; k < 3; k++) {
            float o = k == 0 ? uFrom.x : (k == 1 ? uFrom.y : uFrom.z);
            float dk = k == 0 ? rd.x : (k == 1 ? rd.y : rd.z);
            float l = k == 0 ? lo.x : (k == 1 ? lo.y : lo.z);
            float h = k == 0 ? hi.x : (k == 1 ? hi.y : hi.z);
            if (dk == 0.0) {
                if (o < l || o > h) inBox = false;
            } else {
                float a = (l - o) / dk, b = (h - o) / dk;
                t = max(t, min(a, b));
                tmax = min(tmax, max(a, b));
            }
        }
        if (!(t <= tmax)) inBox = false;
    }
    bool refining = false;
    for (int i = 0; i < MARCH_STEPS + 64; i++) {
        if (!inBox) break;
        float d = map(uFrom + t * rd);
        if (d < max(MARCH_REFINE * pixel * t, MARCH_FLOOR)) { hit = true; break; }
        refining = d < max(MARCH_EPS * pixel * t, MARCH_FLOOR);
        if (i >= MARCH_STEPS && !refining) break;
        t += abs(d) * uInvLipschitz;
        if (t > tmax) break;
    }
    vec3 col = uBackground;
    if (hit) {
        vec3 p = uFrom + t * rd;
        vec3 a = abs(p);
        float h = max(0.5 * pixel * t, 4e-5 * max(max(a.x, a.y), max(a.z, 1.0)));
        vec3 n = mapNormal(p, h, rd);
        vec3 l = -normalize(uLightDir);
        vec3 c = albedo(p);
        col = uAmbient * c + uLightColor * max(dot(n, l), 0.0) * c;
    }
    gl_FragColor = vec4(linearToSrgb(col.r), linearToSrgb(col.g), linearToSrgb(col.b), 1.0);
}
`;

function fragmentSource(snippet) {
  const code = snippet.replace(/\/\*[\s\S]*?\*\//g, '').replace(/\/\/.*$/gm, '');
  const hasColor = /\bvec3\s+sdfColor\s*\(/.test(code);
  // #line 1: the compile log's line numbers are the snippet's own.
  return PAGE_HEAD + (hasColor ? '#define PAGE_HAS_COLOR 1\n' : '') +
    '#line 1\n' + snippet + '\n' + PAGE_MARCHER;
}

const VERTEX_THREE = `
void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }
`;

// ---- the page --------------------------------------------------------------

const container = document.getElementById('view');
const codeBox = document.getElementById('code');
const logBox = document.getElementById('log');
const statusBox = document.getElementById('status');
codeBox.value = params.get('code') || DEFAULT_SNIPPET;
if (fixedSize) document.body.classList.add('fixed');

function canvasSize() {
  if (fixedSize) return [Number(fixedSize[1]), Number(fixedSize[2]), 1];
  return [window.innerWidth, window.innerHeight, window.devicePixelRatio || 1];
}

// The orbit camera: OrbitControls moves a PerspectiveCamera; the marcher
// takes its position and target.
const eye = new THREE.PerspectiveCamera(view.fov, 1, 0.01, 1000);

function syncEye() {
  eye.position.set(...view.from);
  eye.fov = view.fov;
  eye.updateProjectionMatrix();
  if (controls) {
    controls.target.set(...view.at);
    controls.update();
  }
}

// The camera's basis: forward to the target, right = forward × world up,
// up = right × forward (BRIEF §3), in double precision like sdfc's.
function cameraBasis(from, at) {
  const norm = (v) => { const l = Math.hypot(...v); return l > 0 ? v.map((c) => c / l) : v; };
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  let fw = norm(at.map((c, i) => c - from[i]));
  if (Math.hypot(...fw) === 0) fw = [0, 0, -1];
  let right = cross(fw, [0, 1, 0]);
  if (Math.hypot(...right) === 0) {            // looking straight up or down
    right = cross(fw, Math.abs(fw[2]) < 0.9 ? [0, 0, -1] : [1, 0, 0]);
  }
  right = norm(right);
  return { fw, right, up: cross(right, fw) };
}

function uniformValues() {
  const [w, h, ratio] = canvasSize();
  const basis = cameraBasis(view.from, view.at);
  return {
    uForward: basis.fw,
    uRight: basis.right,
    uUp: basis.up,
    uResolution: [Math.round(w * ratio), Math.round(h * ratio)],
    uFrom: view.from,
    uAt: view.at,
    uTanHalfFov: Math.tan(view.fov * Math.PI / 360),
    uBackground: view.background,
    uLightDir: view.light,
    uLightColor: view.lightColor,
    uAmbient: view.ambient,
    uInvLipschitz: 1 / view.lipschitz,
    uClip: view.box ? 1 : 0,
    uBoxLo: view.box ? view.box[0] : [0, 0, 0],
    uBoxHi: view.box ? view.box[1] : [0, 0, 0],
  };
}

function toThree(v) {
  if (!Array.isArray(v)) return v;
  return v.length === 2 ? new THREE.Vector2(...v) : new THREE.Vector3(...v);
}

// A backend: build(snippet) -> {ok, log}, draw(), canvas.
function threeBackend() {
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  const scene = new THREE.Scene();
  const camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
  const quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), null);
  quad.frustumCulled = false;
  scene.add(quad);
  let failure = null;
  renderer.debug.checkShaderErrors = true;
  renderer.debug.onShaderError = (gl, program, vs, fs) => {
    const parts = [gl.getShaderInfoLog(fs), gl.getShaderInfoLog(vs), gl.getProgramInfoLog(program)];
    failure = parts.map((s) => (s || '').trim()).filter(Boolean).join('\n') || 'the shader does not compile';
  };
  const uniforms = {};
  return {
    canvas: renderer.domElement,
    resize() {
      const [w, h, ratio] = canvasSize();
      renderer.setPixelRatio(ratio);
      renderer.setSize(w, h);
    },
    build(snippet) {
      if (quad.material) quad.material.dispose();
      for (const [k, v] of Object.entries(uniformValues())) uniforms[k] = { value: toThree(v) };
      quad.material = new THREE.ShaderMaterial({
        vertexShader: VERTEX_THREE,
        fragmentShader: fragmentSource(snippet),
        uniforms,
        depthTest: false,
        depthWrite: false,
      });
      failure = null;
      renderer.compile(scene, camera);
      this.draw();
      return failure ? { ok: false, log: failure } : { ok: true, log: '' };
    },
    draw() {
      if (!quad.material) return;
      for (const [k, v] of Object.entries(uniformValues())) uniforms[k].value = toThree(v);
      renderer.render(scene, camera);
    },
  };
}

function webgl1Backend() {
  const canvas = document.createElement('canvas');
  const gl = canvas.getContext('webgl', { antialias: false, preserveDrawingBuffer: true });
  if (!gl) throw new Error('this browser has no WebGL 1 context');
  const buffer = gl.createBuffer();
  gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
  const vs = gl.createShader(gl.VERTEX_SHADER);
  gl.shaderSource(vs, 'attribute vec2 corner;\nvoid main() { gl_Position = vec4(corner, 0.0, 1.0); }\n');
  gl.compileShader(vs);
  let program = null;
  return {
    canvas,
    resize() {
      const [w, h, ratio] = canvasSize();
      canvas.width = Math.round(w * ratio);
      canvas.height = Math.round(h * ratio);
      canvas.style.width = w + 'px';
      canvas.style.height = h + 'px';
    },
    build(snippet) {
      if (program) gl.deleteProgram(program);
      program = null;
      const fs = gl.createShader(gl.FRAGMENT_SHADER);
      gl.shaderSource(fs, 'precision highp float;\n' + fragmentSource(snippet));
      gl.compileShader(fs);
      if (!gl.getShaderParameter(fs, gl.COMPILE_STATUS)) {
        const log = gl.getShaderInfoLog(fs) || 'the shader does not compile';
        gl.deleteShader(fs);
        return { ok: false, log: log.trim() };
      }
      const p = gl.createProgram();
      gl.attachShader(p, vs);
      gl.attachShader(p, fs);
      gl.bindAttribLocation(p, 0, 'corner');
      gl.linkProgram(p);
      gl.deleteShader(fs);
      if (!gl.getProgramParameter(p, gl.LINK_STATUS)) {
        const log = gl.getProgramInfoLog(p) || 'the shader does not link';
        gl.deleteProgram(p);
        return { ok: false, log: log.trim() };
      }
      program = p;
      this.draw();
      return { ok: true, log: '' };
    },
    draw() {
      if (!program) return;
      gl.viewport(0, 0, canvas.width, canvas.height);
      gl.useProgram(program);
      for (const [k, v] of Object.entries(uniformValues())) {
        const loc = gl.getUniformLocation(program, k);
        if (loc === null) continue;
        if (!Array.isArray(v)) gl.uniform1f(loc, v);
        else if (v.length === 2) gl.uniform2fv(loc, v);
        else gl.uniform3fv(loc, v);
      }
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
      gl.enableVertexAttribArray(0);
      gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
    },
  };
}

const backend = mode === 'webgl1' ? webgl1Backend() : threeBackend();
container.appendChild(backend.canvas);
backend.resize();

const controls = new OrbitControls(eye, backend.canvas);
controls.enableDamping = false;
controls.addEventListener('change', () => {
  view.from = eye.position.toArray();
  view.at = controls.target.toArray();
  backend.draw();
});
syncEye();

let lastLog = '';

// Hints a snippet may carry in its comments (sdfc writes them when it
// knows): `// lipschitz: L` (the marcher steps by d / L) and
// `// bounds: [x, y, z] .. [x, y, z]` (rays start where they enter the box).
// URL parameters and setView() win over them.
function snippetHints(text) {
  const hints = {};
  const lip = text.match(/^\s*\/\/\s*lipschitz:\s*([-+0-9.eE]+)/m);
  if (lip && Number(lip[1]) >= 1) hints.lipschitz = Number(lip[1]);
  const b = text.match(/^\s*\/\/\s*bounds:\s*\[([^\]]*)\]\s*\.\.\s*\[([^\]]*)\]/m);
  if (b) {
    const lo = b[1].split(',').map(Number), hi = b[2].split(',').map(Number);
    if (lo.length === 3 && hi.length === 3 && lo.concat(hi).every(Number.isFinite)) hints.box = [lo, hi];
  }
  return hints;
}

const pinned = { lipschitz: params.has('lipschitz'), box: params.has('box') };

function render() {
  const hints = snippetHints(codeBox.value);
  if (!pinned.lipschitz) view.lipschitz = hints.lipschitz || 1;
  if (!pinned.box) view.box = hints.box || null;
  const result = backend.build(codeBox.value);
  lastLog = result.log;
  logBox.textContent = result.ok ? '' : result.log;
  statusBox.textContent = (result.ok ? 'compiled' : 'compile error') + ` (${mode})`;
  return result;
}

document.getElementById('render').addEventListener('click', render);
codeBox.addEventListener('keydown', (e) => {
  if (e.key === 'Enter' && (e.ctrlKey || e.metaKey)) { e.preventDefault(); render(); }
});
window.addEventListener('resize', () => { if (!fixedSize) { backend.resize(); backend.draw(); } });

window.sdfcDemo = {
  mode,
  setCode(text) { codeBox.value = text; },
  render,
  setCamera(from, at, fov) {
    view.from = from.slice();
    view.at = at.slice();
    if (fov !== undefined) view.fov = fov;
    syncEye();
    backend.draw();
  },
  setView(opts) {
    if (opts.background) view.background = opts.background.slice();
    if (opts.light) view.light = opts.light.slice();
    if (opts.lightColor) view.lightColor = opts.lightColor.slice();
    if (opts.ambient) view.ambient = opts.ambient.slice();
    if (opts.lipschitz) {
      view.lipschitz = Math.max(1, opts.lipschitz);
      pinned.lipschitz = true;
    }
    if (opts.box !== undefined) {
      view.box = opts.box ? [opts.box[0].slice(), opts.box[1].slice()] : null;
      pinned.box = true;
    }
    backend.draw();
  },
  camera() { return { from: view.from.slice(), at: view.at.slice(), fov: view.fov }; },
  log() { return lastLog; },
  canvas() { return backend.canvas; },
};

render();
