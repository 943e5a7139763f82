/* loader.c: finding and loading modules: the stdlib's embedded texts,
 * files relative to the importing one, import cycles, modules loaded once,
 * and what --sandbox allows (docs/language.md, "Items"; docs/reliability.md).
 * Reading a file's text is source.c's; checking what a module says is
 * sema.c's.
 */
#include "sema_priv.h"

#include "limit.h"
#include "source.h"
#include "stdlib_files.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>


static const StdlibFile *test_stdlib;
static int test_nstdlib = -1;

void sema_use_stdlib(const StdlibFile *files, int n)
{
    test_stdlib = files;
    test_nstdlib = files ? n : -1;
}

static const StdlibFile *std_find(const char *name)
{
    const StdlibFile *files = test_nstdlib >= 0 ? test_stdlib : stdlib_files;
    int n = test_nstdlib >= 0 ? test_nstdlib : stdlib_nfiles;
    for (int i = 0; i < n; i++)
        if (strcmp(files[i].name, name) == 0)
            return &files[i];
    return NULL;
}

/* The stdlib module nearest to a misspelt name, or NULL. */
static const char *nearest_module(const char *name)
{
    const StdlibFile *files = test_nstdlib >= 0 ? test_stdlib : stdlib_files;
    int n = test_nstdlib >= 0 ? test_nstdlib : stdlib_nfiles;
    const char *cands[64];
    int k = 0;
    for (int i = 0; i < n && k < 64; i++)
        cands[k++] = files[i].name;
    return diag_nearest(name, cands, k);
}

static bool ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && strcmp(s + n - k, suffix) == 0;
}

/* The folder of a module path as shown ("." when it has none). */
const char *sema_folder_of(Arena *a, const char *path)
{
    if (!path || path[0] == '<' || !strchr(path, '/'))
        return ".";
    const char *slash = strrchr(path, '/');
    if (slash == path)
        return "/";
    return arena_strndup(a, path, (size_t)(slash - path));
}

void sema_note_file(Checker *C, const char *path)
{
    Program *P = C->prog;
    for (int i = 0; i < P->nfiles; i++)
        if (strcmp(P->files[i], path) == 0)
            return;
    ARRAY_PUSH(C->arena, P->files, P->nfiles, C->capfiles, path);
}

static Module *find_loaded(Checker *C, const char *key)
{
    for (int i = 0; i < C->nloaded; i++)
        if (strcmp(C->loaded[i].key, key) == 0)
            return C->loaded[i].module;
    return NULL;
}


/* An import reads only a regular file (a FIFO would block, a device
 * never end) and, under --sandbox, only one inside the scene's folder
 * once every symlink is resolved.  A refused file is never read, so no
 * line of it can be quoted. */
static bool import_allowed(Checker *C, SrcLoc loc, const char *name, const char *real)
{
    struct stat st;
    if (stat(real, &st) != 0 || !S_ISREG(st.st_mode)) {
        diag_error(C->diag, loc, "cannot import '%s': not a regular file", name);
        return false;
    }
    if (!C->sandbox)
        return true;
    size_t n = strlen(C->sandbox);
    bool inside = strncmp(real, C->sandbox, n) == 0 &&
                  (real[n] == '/' || (n > 0 && C->sandbox[n - 1] == '/'));
    if (!inside) {
        diag_error(C->diag, loc,
                   "cannot import '%s': --sandbox allows only the stdlib and files in %s", name,
                   C->sandbox);
        return false;
    }
    return true;
}

Module *sema_resolve_import(Checker *C, Module *m, Item *it)
{
    const char *s = it->u.import.path ? it->u.import.path : "";
    SrcLoc loc = it->u.import.path_loc.line > 0 ? it->u.import.path_loc : it->loc;
    bool plain = !strchr(s, '/') && !ends_with(s, ".sdf");
    const char *display, *key, *text = NULL;
    bool is_std = false;
    const StdlibFile *sf = plain ? std_find(s) : NULL;
    if (sf) {
        display = key = arena_printf(C->arena, "<stdlib>/%s.sdf", s);
        text = sf->text;
        is_std = true;
    } else {
        const char *file = ends_with(s, ".sdf") ? s : arena_printf(C->arena, "%s.sdf", s);
        const char *dir = m == C->repl && C->prog->main ? sema_folder_of(C->arena, C->prog->main->path)
                                                         : sema_folder_of(C->arena, m->path);
        display = file[0] == '/' ? file : arena_printf(C->arena, "%s/%s", dir, file);
        char *real = m->is_stdlib ? NULL : realpath(display, NULL);
        if (!real && !m->is_stdlib)
            sema_note_file(C, display);  /* created later, it is what an edit makes */
        if (!real) {
            const char *near = plain ? nearest_module(s) : NULL;
            if (near)
                diag_error(C->diag, loc,
                           "cannot find module '%s' (looked in the stdlib and %s); did you mean '%s'?",
                           s, display, near);
            else if (plain)
                diag_error(C->diag, loc, "cannot find module '%s' (looked in the stdlib and %s)", s,
                           display);
            else
                diag_error(C->diag, loc, "cannot find module '%s' (looked in %s)", s, display);
            return NULL;
        }
        key = arena_strdup(C->arena, real);
        free(real);
        sema_note_file(C, key);
        if (!import_allowed(C, loc, s, key))
            return NULL;
    }
    for (int i = 0; i < C->nstack; i++)
        if (strcmp(C->stack[i].key, key) == 0) {
            size_t len = 0;
            for (int j = i; j < C->nstack; j++)
                len += strlen(C->stack[j].display) + 4;
            len += strlen(C->stack[i].display) + 1;
            char *chain = arena_alloc(C->arena, len);
            for (int j = i; j < C->nstack; j++) {
                strcat(chain, C->stack[j].display);
                strcat(chain, " -> ");
            }
            strcat(chain, C->stack[i].display);
            diag_error(C->diag, loc, "import cycle: %s", chain);
            return NULL;
        }
    Module *done = find_loaded(C, key);
    if (done)
        return done;
    if (!text) {
        long nul_at;
        text = source_read_file(C->arena, display, &nul_at);
        if (!text) {
            diag_error(C->diag, loc, "cannot read '%s': %s", display, source_read_error(C->arena, errno));
            return NULL;
        }
        source_check_nul(C->diag, display, text, nul_at);
    }
    return sema_load_text(C, display, key, text, is_std);
}

/* Parses one module, then (depth first) what it imports; appends it to
 * Program.modules after them. */
Module *sema_load_text(Checker *C, const char *display, const char *key, const char *text,
                       bool is_std)
{
    Program *P = C->prog;
    diag_add_source(C->diag, display, text);
    int before = diag_error_count(C->diag);
    Module *m = parse_module(C->arena, C->diag, display, text);
    if (diag_error_count(C->diag) > before)
        C->parse_failed = true;
    m->path = display;
    m->text = text;
    m->is_stdlib = is_std;
    Loaded l = {key, m};
    ARRAY_PUSH(C->arena, C->loaded, C->nloaded, C->caploaded, l);
    Loading s = {key, display};
    ARRAY_PUSH(C->arena, C->stack, C->nstack, C->capstack, s);
    for (int i = 0; i < m->nitems; i++) {
        Item *it = m->items[i];
        if (it->kind == I_FN)
            it->u.fn->module = m;
        if (it->kind == I_IMPORT)
            it->u.import.module = sema_resolve_import(C, m, it);
    }
    C->nstack--;
    ARRAY_PUSH(C->arena, P->modules, P->nmodules, C->capmodules, m);
    return m;
}

void sema_load_prelude(Checker *C)
{
    const StdlibFile *sf = std_find(STDLIB_PRELUDE);
    if (!sf)
        return;
    const char *path = "<stdlib>/" STDLIB_PRELUDE ".sdf";
    sema_load_text(C, path, path, sf->text, true);
}

