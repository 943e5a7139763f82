// demo.js: the paste-box page's ray marcher around a pasted `sdf`.
//
// The pasted snippet (docs/glsl.md, the paste-box contract) goes between the page's own uniforms and
// helpers and its marcher, in one fragment shader written so that it is
// GLSL ES 1.00 and 3.00 at once: in WebGL 2 Three.js's ShaderMaterial
// compiles it (as ES 3.00, with its own prefix); with ?webgl=1 the page
// compiles the same text itself on a raw WebGL 1 context (Three.js no
// longer drives WebGL 1).  The camera model and the shading are sdfc's
// (docs/rendering.md and the full shader of `sdfc --emit-glsl=full`), so a paste
// looks like `sdfc scene.sdf -o out.png` with the same camera.
//
// window.sdfcDemo is the page's API (the browser test drives it):
//   setCode(text), render() -> {ok, log}, setCamera(from, at, fov),
//   setView({background, light, lightColor, ambient, lipschitz, box}), log(),
//   camera(), mode ('webgl2'|'webgl1'),
//   canvas(), setTime(t) (stops the clock at t seconds), play(), time(),
//   moving() (whether the snippet reads sdfc_time).
//
// Time: the page declares `uniform float sdfc_time;` (what a snippet's
// `// needs:` line asks for, docs/glsl.md) and, while the pasted snippet
// reads it, advances it in seconds and draws on every
// requestAnimationFrame.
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

// The page's own names: a snippet must not clash with them (docs/glsl.md).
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
uniform float sdfc_time;   // seconds: what a snippet's needs line asks for (docs/glsl.md)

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

// sdfc's marcher (src/render.c, docs/rendering.md "Marching"), as its full
// shader writes it, in GLSL ES 1.00: sphere tracing by d / L to the cone of
// half a pixel's footprint; there, probes along the secant of the last two
// samples, plain steps and the sign change narrowed by regula falsi decide
// whether the ray meets the surface, to a hundredth of a pixel (the
// silhouette at the pixel centre).  Gives t, or -1.0 for a miss.
const int MARCH_STEPS = 256;
const float MARCH_FAR = 100.0;
const float MARCH_EPS = 0.5;          // the cone, in pixel footprints
const float MARCH_REFINE = 0.01;      // the silhouette, in pixel footprints
const float MARCH_FLOOR = 1e-5;

void probeAhead(float d, inout float t, inout float tPrev, inout float dPrev, float tmax) {
    float r = d * uInvLipschitz;
    float ahead = 2.0 * r;
    if (dPrev > d && t > tPrev) ahead = max(ahead, d * (t - tPrev) / (dPrev - d) * 1.05);
    ahead = min(ahead, 256.0 * r);
    tPrev = t;
    dPrev = d;
    t += ahead;
    if (t > tmax && tPrev < tmax) t = tmax;
}

float marchRay(vec3 ro, vec3 rd, float t, float tmax, float pixel) {
    float tPrev = t, dPrev = 1e30, rPrev = 0.0, stepLen = 0.0, sgn = 1.0;
    float lo = 0.0, hi = 0.0, dlo = 0.0, dhi = 0.0;
    int phase = 0;   // 0 march, 1 refine, 2 probe, 3 bisect
    int mode = 0;    // of a probe: 0 from the cone, 1 a hit, 2 the last look
    int extra = 0, refined = 0, side = 0, steps = 0;
    bool boosted = false, glideFailed = false;
    for (int i = 0; i < MARCH_STEPS + 320; i++) {
        float d = map(ro + rd * t);
        steps++;
        if (d != d) return -1.0;
        if (steps == 1 && d < 0.0) sgn = -1.0;
        d *= sgn;
        float thr = max(MARCH_EPS * pixel * t, MARCH_FLOOR);
        float thrR = max(MARCH_REFINE * pixel * t, MARCH_FLOOR);
        float done = max(thrR * 1e-3, MARCH_FLOOR * 0.1);
        if (phase == 3) {
            extra++;
            if (abs(d) < done) return t;
            if (d < 0.0) { hi = t; dhi = d; if (side == -1) dlo *= 0.5; side = -1; }
            else { lo = t; dlo = d; if (side == 1) dhi *= 0.5; side = 1; }
            float w = hi - lo;
            if (w < 1e-3 * pixel * t || w <= 0.0 || extra >= 24) return lo;
            float f = dlo / (dlo - dhi);
            t = lo + w * (f != f ? 0.5 : clamp(f, 0.001, 0.999));
            continue;
        }
        if (phase == 2) {
            extra++;
            if (d < 0.0 && -d < done) return t;
            if (d < 0.0) {
                phase = 3; lo = tPrev; dlo = dPrev; hi = t; dhi = d; side = 0; extra = 0;
                float f = dlo / (dlo - dhi);
                t = lo + (hi - lo) * (f != f ? 0.5 : clamp(f, 0.01, 0.99));
                continue;
            }
            bool covered = (dPrev + d) * uInvLipschitz >= (t - tPrev) * (1.0 - 1e-6);
            bool closer = d < dPrev && t <= tmax && (covered || mode == 2);
            if (closer && t >= tmax) return -1.0;
            if (!closer || (extra >= 6 && !(d < thrR))) {
                if (mode == 1) return closer ? t : tPrev;
                if (mode == 2) return -1.0;
                if (closer) { tPrev = t; dPrev = d; }
                phase = 1;
                rPrev = dPrev * uInvLipschitz; stepLen = rPrev;
                t = tPrev + rPrev;
                continue;
            }
            if (d < thrR) mode = 1;
            if (d < done || extra >= 6) return t;
            probeAhead(d, t, tPrev, dPrev, tmax);
            continue;
        }
        float r = abs(d) * uInvLipschitz;
        if (stepLen > rPrev * 1.000001 && (r + rPrev < stepLen || d < 0.0)) {
            glideFailed = boosted;   // the balls do not overlap: back, a plain step
            stepLen = rPrev;
            t = tPrev + rPrev;
            continue;
        }
        if (d < 0.0 && -d < done) return t;
        if (d < 0.0) {
            phase = 3; lo = tPrev; dlo = dPrev; hi = t; dhi = d; side = 0; extra = 0;
            float f = dlo / (dlo - dhi);
            t = lo + (hi - lo) * (f != f ? 0.5 : clamp(f, 0.01, 0.99));
            continue;
        }
        if (d < thrR || (phase == 0 && d < thr)) {
            mode = d < thrR ? 1 : 0;
            if (d < done) return t;
            phase = 2; extra = 0;
            probeAhead(d, t, tPrev, dPrev, tmax);
            continue;
        }
        if (phase == 1 && d > thr) { phase = 0; refined = 0; }
        if (phase == 1) {
            refined++;
            if (mod(float(refined), 8.0) == 0.0 && d < dPrev) {
                mode = 0; phase = 2; extra = 0;
                probeAhead(d, t, tPrev, dPrev, tmax);
                continue;
            }
        }
        if (steps >= MARCH_STEPS + (phase == 1 ? 64 : 0)) {
            if (d < dPrev && d < 64.0 * thr) {
                mode = 2; phase = 2; extra = 0;
                probeAhead(d, t, tPrev, dPrev, tmax);
                continue;
            }
            return -1.0;
        }
        float w = 1.0;
        if (!glideFailed && d > dPrev) w = 1.8;
        if (phase == 1 && !glideFailed && d >= 0.8 * dPrev) w = max(w, 1.9);
        boosted = w > 1.0;
        glideFailed = false;
        tPrev = t;
        dPrev = d;
        rPrev = r;
        stepLen = w * r;
        t += stepLen;
        if (t > tmax) {
            if (w > 1.0 && tPrev + r < tmax) { stepLen = r; t = tPrev + r; }
            else return -1.0;
        }
    }
    return -1.0;
}

// The gradient by central differences, facing the viewer; where the field
// is far from linear across the step, once more with a step 8 times
// smaller (a tight curve), then, if still so (a crease, a kink), the
// smaller one-sided difference per axis, the slope on the point's side:
// sdfc's own normals (docs/rendering.md, "Normals"), with one smaller step
// where sdfc takes up to three (more would make the shader too big for a
// software renderer to compile quickly).
vec3 centralDiff(vec3 p, float h, out vec3 fp, out vec3 fm) {
    fp = vec3(map(p + vec3(h, 0.0, 0.0)), map(p + vec3(0.0, h, 0.0)), map(p + vec3(0.0, 0.0, h)));
    fm = vec3(map(p - vec3(h, 0.0, 0.0)), map(p - vec3(0.0, h, 0.0)), map(p - vec3(0.0, 0.0, h)));
    return abs(fp + fm) / (2.0 * h);
}

vec3 mapNormal(vec3 p, float h, vec3 rd) {
    vec3 a = abs(p);
    float hmin = 4e-5 * max(max(a.x, a.y), max(a.z, 1.0));
    vec3 fp, fm;
    vec3 b3 = centralDiff(p, h, fp, fm);
    float bend = max(b3.x, max(b3.y, b3.z));
    vec3 g = (fp - fm) / (2.0 * h);
    if ((length(g) < 0.25 || bend > 0.02) && h / 8.0 >= hmin) {
        h /= 8.0;
        b3 = centralDiff(p, h, fp, fm);
        bend = max(b3.x, max(b3.y, b3.z));
        g = (fp - fm) / (2.0 * h);
    }
    if (bend > 0.02) {
        float f0 = map(p);
        vec3 gf = (fp - f0) / h;
        vec3 gb = (f0 - fm) / h;
        g = mix(gb, gf, step(abs(gf), abs(gb)));
    }
    float l = length(g);
    vec3 n = l > 0.0 ? g / l : -rd;
    return dot(n, rd) > 0.0 ? -n : n;
}

float linearToSrgb(float c) {
    c = clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

void main() {
    // docs/rendering.md, "Camera": gl_FragCoord is the pixel centre with y up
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
    if (inBox) {
        float th = marchRay(uFrom, rd, t, tmax, pixel);
        hit = th >= 0.0;
        t = th;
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
  // `// entry: NAME` (sdfc --glsl-entry NAME): the distance function the
  // marcher calls is NAME, not sdf
  const entry = snippet.match(/^\s*\/\/\s*entry:\s*([A-Za-z_][A-Za-z0-9_]*)\s*$/m);
  const rename = entry && entry[1] !== 'sdf' ? `#define sdf ${entry[1]}\n` : '';
  // #line 1: the compile log's line numbers are the snippet's own.
  return PAGE_HEAD + (hasColor ? '#define PAGE_HAS_COLOR 1\n' : '') +
    '#line 1\n' + snippet + '\n' + rename + PAGE_MARCHER;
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
// up = right × forward (docs/rendering.md), in double precision like sdfc's.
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
    sdfc_time: clock.now(),
  };
}

// The scene's clock: seconds since play() (or the page's start), less the
// time it stood still; setTime(t) stops it at t.
const clock = {
  playing: true,
  start: performance.now(),
  stopped: 0,
  now() { return this.playing ? (performance.now() - this.start) / 1000 : this.stopped; },
  set(t) { this.playing = false; this.stopped = t; },
  play() { if (!this.playing) { this.start = performance.now() - this.stopped * 1000; this.playing = true; } },
};
let moving = false;         // the snippet reads sdfc_time: draw every frame

function tick() {
  if (moving && clock.playing) backend.draw();
  requestAnimationFrame(tick);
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
      // The new material is compiled before the old one goes: a paste that
      // does not compile leaves the last good picture (docs/demo.md).
      const old = quad.material;
      for (const [k, v] of Object.entries(uniformValues())) uniforms[k] = { value: toThree(v) };
      const material = new THREE.ShaderMaterial({
        vertexShader: VERTEX_THREE,
        fragmentShader: fragmentSource(snippet),
        uniforms,
        depthTest: false,
        depthWrite: false,
      });
      quad.material = material;
      failure = null;
      renderer.compile(scene, camera);
      this.draw();                    // Three.js reads the compile log on first use
      if (failure) {
        quad.material = old;
        material.dispose();
        this.draw();
        return { ok: false, log: failure };
      }
      if (old) old.dispose();
      return { ok: true, log: '' };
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
// knows): `// lipschitz: L` (the marcher steps by d / L),
// `// bounds: [x, y, z] .. [x, y, z]` (rays start where they enter the box),
// `// camera: from [x, y, z] at [x, y, z] fov F` and `// background: [r, g, b]`
// (the scene's own view).  URL parameters and setView()/setCamera() win
// over them; a camera hint is applied when it changes, so orbiting survives
// pressing Render again.
function vec3Of(text) {
  const v = text.split(',').map(Number);
  return v.length === 3 && v.every(Number.isFinite) ? v : null;
}

function snippetHints(text) {
  const hints = {};
  const cam = text.match(/^\s*\/\/\s*camera:\s*from\s*\[([^\]]*)\]\s*at\s*\[([^\]]*)\]\s*fov\s*([-+0-9.eE]+)/m);
  if (cam) {
    const from = vec3Of(cam[1]), at = vec3Of(cam[2]), fov = Number(cam[3]);
    if (from && at && fov > 0 && fov < 180) hints.camera = { from, at, fov, key: cam[0] };
  }
  const bg = text.match(/^\s*\/\/\s*background:\s*\[([^\]]*)\]/m);
  if (bg && vec3Of(bg[1])) hints.background = vec3Of(bg[1]);
  const lip = text.match(/^\s*\/\/\s*lipschitz:\s*([-+0-9.eE]+)/m);
  if (lip && Number(lip[1]) >= 1) hints.lipschitz = Number(lip[1]);
  const b = text.match(/^\s*\/\/\s*bounds:\s*\[([^\]]*)\]\s*\.\.\s*\[([^\]]*)\]/m);
  if (b) {
    const lo = b[1].split(',').map(Number), hi = b[2].split(',').map(Number);
    if (lo.length === 3 && hi.length === 3 && lo.concat(hi).every(Number.isFinite)) hints.box = [lo, hi];
  }
  return hints;
}

const pinned = { lipschitz: params.has('lipschitz'), box: params.has('box'),
  camera: params.has('from') || params.has('at') || params.has('fov'), background: params.has('bg') };
let appliedCamera = null;

function render() {
  const hints = snippetHints(codeBox.value);
  if (!pinned.lipschitz) view.lipschitz = hints.lipschitz || 1;
  if (!pinned.box) view.box = hints.box || null;
  if (!pinned.background && hints.background) view.background = hints.background;
  if (!pinned.camera && hints.camera && hints.camera.key !== appliedCamera) {
    appliedCamera = hints.camera.key;
    view.from = hints.camera.from;
    view.at = hints.camera.at;
    view.fov = hints.camera.fov;
    syncEye();
  }
  const result = backend.build(codeBox.value);
  moving = result.ok && /^\s*\/\/\s*needs:\s*uniform\s+float\s+sdfc_time\s*;/m.test(codeBox.value);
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
    pinned.camera = true;
    view.from = from.slice();
    view.at = at.slice();
    if (fov !== undefined) view.fov = fov;
    syncEye();
    backend.draw();
  },
  setView(opts) {
    if (opts.background) {
      view.background = opts.background.slice();
      pinned.background = true;
    }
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
  setTime(t) { clock.set(t); backend.draw(); },
  play() { clock.play(); },
  time() { return clock.now(); },
  moving() { return moving; },
};

render();
requestAnimationFrame(tick);
