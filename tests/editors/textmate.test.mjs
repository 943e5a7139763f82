// textmate.test.mjs: the TextMate grammar of the VS Code extension
// (lang/editors/vscode/syntaxes/sdf.tmLanguage.json) through vscode-textmate
// and vscode-oniguruma, the libraries VS Code itself highlights with
// (devDependencies of lang/editors/vscode, `npm ci` there: make deps).
//
//   node tests/editors/textmate.test.mjs      (from the repository root)
//
// 1. Every examples/**/*.sdf, stdlib/*.sdf and tests/editors/sample.sdf is
//    tokenized line by line: no exception, no line whose tokens leave a gap
//    or stop short of its end, the rule stack back at the top level at the
//    end of the file (no unclosed comment or block), and no token scoped
//    entity.name.function.sdf whose text is a builtin or stdlib name (a
//    name list that lost one).
// 2. Each place of tests/editors/scopes.txt has its scope.
// Prints `ok   ...` / `FAIL ...` lines and exits 1 when any failed.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const root = process.cwd();
const ext = path.join(root, 'lang/editors/vscode');
const require = createRequire(path.join(ext, 'package.json'));
const vsctm = require('vscode-textmate');
const oniguruma = require('vscode-oniguruma');

const wasm = fs.readFileSync(require.resolve('vscode-oniguruma/release/onig.wasm'));
await oniguruma.loadWASM(wasm.buffer.slice(wasm.byteOffset, wasm.byteOffset + wasm.byteLength));
const registry = new vsctm.Registry({
    onigLib: Promise.resolve({
        createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
        createOnigString: (s) => new oniguruma.OnigString(s),
    }),
    loadGrammar: async (scopeName) => {
        if (scopeName !== 'source.sdf') return null;
        const file = path.join(ext, 'syntaxes/sdf.tmLanguage.json');
        return vsctm.parseRawGrammar(fs.readFileSync(file, 'utf8'), file);
    },
});
const grammar = await registry.loadGrammar('source.sdf');

let passed = 0, failed = 0;
const ok = (what) => { passed++; console.log(`ok   ${what}`); };
const bad = (what) => { failed++; console.log(`FAIL ${what}`); };

// tokenize(file) -> lines of tokens {start, end, text, scopes}, or throws
const cache = new Map();
function tokenize(file) {
    if (cache.has(file)) return cache.get(file);
    const lines = fs.readFileSync(path.join(root, file), 'utf8').split('\n');
    let stack = vsctm.INITIAL;
    const out = [];
    for (const line of lines) {
        const r = grammar.tokenizeLine(line, stack);
        const toks = r.tokens.map((t, i) => ({
            start: t.startIndex,
            end: i + 1 < r.tokens.length ? r.tokens[i + 1].startIndex : line.length,
            scopes: t.scopes,
        }));
        toks.forEach((t) => { t.text = line.slice(t.start, t.end); });
        out.push({ line, toks });
        stack = r.ruleStack;
    }
    const result = { lines: out, closed: stack.depth === 1 };
    cache.set(file, result);
    return result;
}

function walk(dir, pred) {
    const found = [];
    for (const e of fs.readdirSync(path.join(root, dir), { withFileTypes: true })) {
        const rel = path.join(dir, e.name);
        if (e.isDirectory()) found.push(...walk(rel, pred));
        else if (pred(e.name)) found.push(rel);
    }
    return found.sort();
}

// the names the grammar knows (its lists), to catch a call tokenized as a plain call
const raw = JSON.parse(fs.readFileSync(path.join(ext, 'syntaxes/sdf.tmLanguage.json'), 'utf8'));
const known = new Set();
for (const key of ['builtin-function', 'stdlib-function']) {
    const m = /\(\?:(.*)\)\\b/.exec(raw.repository[key].match);
    m[1].split('|').forEach((n) => known.add(n.replace(/\\/g, '')));
}

// 1. every scene file
const files = [...walk('examples', (n) => n.endsWith('.sdf')), ...walk('stdlib', (n) => n.endsWith('.sdf')),
    'tests/editors/sample.sdf'];
for (const file of files) {
    let t;
    try {
        t = tokenize(file);
    } catch (e) {
        bad(`${file}: tokenizing threw ${e}`);
        continue;
    }
    const problems = [];
    t.lines.forEach(({ line, toks }, i) => {
        let at = 0;
        for (const tok of toks) {
            if (tok.start !== at) problems.push(`line ${i + 1}: a gap at column ${at + 1}`);
            at = tok.end;
            if (tok.scopes.includes('entity.name.function.sdf') && known.has(tok.text))
                problems.push(`line ${i + 1}: ${tok.text} is a plain call`);
        }
        if (line.length > 0 && at !== line.length) problems.push(`line ${i + 1}: tokens stop at ${at}`);
    });
    if (!t.closed) problems.push('the file ends inside a comment or block');
    if (problems.length === 0) ok(`${file}: ${t.lines.length} lines tokenized`);
    else bad(`${file}: ${problems.slice(0, 5).join('; ')}`);
}

// 2. the places of scopes.txt
function findToken(text, token, nth) {
    const word = (c) => /\w/.test(c || ' ');
    for (let i = text.indexOf(token); i >= 0; i = text.indexOf(token, i + 1)) {
        const alone = !(word(token[0]) && word(text[i - 1])) &&
            !(word(token[token.length - 1]) && word(text[i + token.length]));
        if (alone && --nth === 0) return i;
    }
    return -1;
}
const spec = fs.readFileSync(path.join(root, 'tests/editors/scopes.txt'), 'utf8').split('\n');
spec.forEach((entry, n) => {
    entry = entry.trim();
    if (!entry || entry.startsWith('#')) return;
    const [file, lno, tokenSpec, scope] = entry.split(/\s+/);
    let token = tokenSpec, nth = 1;
    const m = /^(.+)@(\d+)$/.exec(tokenSpec);
    if (m) { token = m[1]; nth = Number(m[2]); }
    const { lines } = tokenize(file);
    const { line, toks } = lines[Number(lno) - 1];
    const col = findToken(line, token, nth);
    if (col < 0) { bad(`scopes.txt:${n + 1}: no ${token} on ${file}:${lno}`); return; }
    const tok = toks.find((t) => t.start <= col && col < t.end);
    const where = `${file}:${lno}:${col + 1} ${token}`;
    if (tok && tok.scopes.includes(scope)) ok(`textmate: ${where} is ${scope}`);
    else bad(`textmate: ${where} is [${tok ? tok.scopes.join(' ') : 'no token'}], want ${scope} (scopes.txt:${n + 1})`);
});

console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
