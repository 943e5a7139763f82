/* diag.c: diagnostics context and printer (see diag.h). */
#include "diag.h"

#include "mem.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

enum {
    DIAG_MSG_MAX = 400,         /* characters of a message before its middle is cut */
    DIAG_LINE_MAX = 160         /* columns of a source line shown around the caret */
};

typedef struct Source {
    const char *file, *text;
} Source;

struct DiagCtx {
    Diag *items;
    int n, cap;
    int errors, limit;
    bool dropping;              /* the last warning was not recorded: nor are its notes */
    Source *sources;
    int nsources, capsources;
};

DiagCtx *diag_new(void)
{
    DiagCtx *d = mem_alloc(sizeof *d);
    d->limit = 50;
    return d;
}

void diag_clear(DiagCtx *d)
{
    for (int i = 0; i < d->n; i++) {
        mem_free(d->items[i].msg);
        mem_free(d->items[i].fixit);
    }
    d->n = 0;
    d->errors = 0;
    d->dropping = false;
}

void diag_free(DiagCtx *d)
{
    if (!d)
        return;
    diag_clear(d);
    mem_free(d->items);
    mem_free(d->sources);
    mem_free(d);
}

void diag_add_source(DiagCtx *d, const char *file, const char *text)
{
    for (int i = 0; i < d->nsources; i++)
        if (strcmp(d->sources[i].file, file) == 0) {
            d->sources[i].text = text;
            return;
        }
    if (d->nsources == d->capsources) {
        d->capsources = d->capsources ? d->capsources * 2 : 8;
        d->sources = mem_realloc(d->sources, (size_t)d->capsources * sizeof(Source));
    }
    d->sources[d->nsources++] = (Source){file, text};
}

void diag_set_limit(DiagCtx *d, int max_errors) { d->limit = max_errors; }

static DiagPolicy policy;

void diag_set_policy(const DiagPolicy *p)
{
    policy = p ? *p : (DiagPolicy){0};
}

bool diag_flag_on(int flag)
{
    return !policy.silent && !(flag >= 0 && flag < 32 && (policy.off & (1u << flag)));
}

/* The message stored, or NULL when it is not (past the limit, or a note of
 * a warning turned off). */
static Diag *add(DiagCtx *d, DiagLevel level, SrcLoc loc, const char *fmt, va_list ap)
{
    if (level == DIAG_NOTE && d->dropping)
        return NULL;
    d->dropping = false;
    if (level == DIAG_ERROR && d->errors++ >= d->limit)
        return NULL;
    if (level != DIAG_ERROR && d->errors > d->limit)
        return NULL;
    char small[DIAG_MSG_MAX + 1];
    va_list ap2;
    va_copy(ap2, ap);
    int len = vsnprintf(small, sizeof small, fmt, ap2);
    va_end(ap2);
    if (len < 0)
        len = 0;
    char *msg;
    if (len <= DIAG_MSG_MAX) {
        msg = mem_strdup(small);
    } else {
        /* a message quoting a huge name (a 50 MB import path) keeps its
         * head and its tail */
        char *full = mem_alloc((size_t)len + 1);
        vsnprintf(full, (size_t)len + 1, fmt, ap);
        size_t head = DIAG_MSG_MAX / 2, tail = DIAG_MSG_MAX / 4;
        char mid[64];
        int nmid = snprintf(mid, sizeof mid, "[... %zu bytes cut ...]", (size_t)len - head - tail);
        msg = mem_alloc(head + (size_t)nmid + tail + 1);
        memcpy(msg, full, head);
        memcpy(msg + head, mid, (size_t)nmid);
        memcpy(msg + head + (size_t)nmid, full + len - tail, tail + 1);
        mem_free(full);
    }
    if (d->n == d->cap) {
        d->cap = d->cap ? d->cap * 2 : 16;
        d->items = mem_realloc(d->items, (size_t)d->cap * sizeof(Diag));
    }
    d->items[d->n] = (Diag){level, loc, msg, 0, NULL};
    return &d->items[d->n++];
}

#define DEFINE_LEVEL(fn, level)                                            \
    void fn(DiagCtx *d, SrcLoc loc, const char *fmt, ...)                  \
    {                                                                      \
        va_list ap;                                                        \
        va_start(ap, fmt);                                                 \
        add(d, level, loc, fmt, ap);                                       \
        va_end(ap);                                                        \
    }
DEFINE_LEVEL(diag_error, DIAG_ERROR)
DEFINE_LEVEL(diag_note, DIAG_NOTE)

static Diag *add_text(DiagCtx *d, DiagLevel level, SrcLoc loc, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static Diag *add_text(DiagCtx *d, DiagLevel level, SrcLoc loc, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    Diag *m = add(d, level, loc, fmt, ap);
    va_end(ap);
    return m;
}

/* A warning under the policy: flag < 0 for one without a name. */
static void add_warning(DiagCtx *d, SrcLoc loc, int flag, const char *name, const char *fmt,
                        va_list ap)
{
    unsigned bit = flag >= 0 && flag < 32 ? 1u << flag : 0;
    if (policy.silent || (policy.off & bit)) {
        d->dropping = true;
        return;
    }
    bool error = policy.all_errors || (policy.error & bit);
    char msg[DIAG_MSG_MAX + 1];
    vsnprintf(msg, sizeof msg, fmt, ap);
    char tag[80] = "";
    if (bit)
        snprintf(tag, sizeof tag, " [-W%s%s]", error ? "error=" : "", name);
    else if (error)
        snprintf(tag, sizeof tag, " [-Werror]");
    add_text(d, error ? DIAG_ERROR : DIAG_WARNING, loc, "%s%s", msg, tag);
}

void diag_warning(DiagCtx *d, SrcLoc loc, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    add_warning(d, loc, -1, NULL, fmt, ap);
    va_end(ap);
}

void diag_warning_flag(DiagCtx *d, SrcLoc loc, int flag, const char *name, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    add_warning(d, loc, flag, name, fmt, ap);
    va_end(ap);
}

void diag_fixit(DiagCtx *d, SrcLoc loc, int len, const char *text, const char *why)
{
    Diag *m = add_text(d, DIAG_NOTE, loc, "replace with `%s`%s%s%s", text, why ? " (" : "",
                       why ? why : "", why ? ")" : "");
    if (!m)
        return;
    m->len = len > 0 ? len : 0;
    m->fixit = mem_strdup(text);
}

void diag_verror(DiagCtx *d, SrcLoc loc, const char *prefix, const char *fmt, va_list ap)
{
    if (!prefix) {
        add(d, DIAG_ERROR, loc, fmt, ap);
        return;
    }
    char msg[DIAG_MSG_MAX + 1];
    vsnprintf(msg, sizeof msg, fmt, ap);
    diag_error(d, loc, "%s%s", prefix, msg);
}

int diag_error_count(const DiagCtx *d) { return d->errors; }
int diag_count(const DiagCtx *d) { return d->n; }
const Diag *diag_get(const DiagCtx *d, int i) { return &d->items[i]; }

static const char *find_line(const DiagCtx *d, SrcLoc loc, size_t *len);

const char *diag_source_at(const DiagCtx *d, SrcLoc loc)
{
    size_t len;
    const char *line = find_line(d, loc, &len);
    if (!line || loc.col < 1 || (size_t)loc.col - 1 > len)
        return NULL;
    return line + loc.col - 1;
}

static const char *find_line(const DiagCtx *d, SrcLoc loc, size_t *len)
{
    if (!loc.file || loc.line < 1)
        return NULL;
    const char *text = NULL;
    for (int i = 0; i < d->nsources; i++)
        if (strcmp(d->sources[i].file, loc.file) == 0)
            text = d->sources[i].text;
    if (!text)
        return NULL;
    for (int line = 1; line < loc.line; line++) {
        const char *nl = strchr(text, '\n');
        if (!nl)
            return NULL;
        text = nl + 1;
    }
    *len = strcspn(text, "\r\n");
    return text;
}

static const char *level_name(DiagLevel l)
{
    return l == DIAG_ERROR ? "error" : l == DIAG_WARNING ? "warning" : "note";
}

void diag_print_one(const DiagCtx *d, const Diag *m, FILE *out, bool with_source)
{
    if (m->loc.file && m->loc.line > 0)
        fprintf(out, "%s:%d:%d: %s: %s\n", m->loc.file, m->loc.line, m->loc.col,
                level_name(m->level), m->msg);
    else
        fprintf(out, "sdfc: %s: %s\n", level_name(m->level), m->msg);
    size_t len = 0;
    const char *line = with_source ? find_line(d, m->loc, &len) : NULL;
    if (!line)
        return;
    /* A long line is shown as a window around the caret, "..." marking
     * what is cut (as clang does). */
    size_t caret = m->loc.col > 0 ? (size_t)m->loc.col - 1 : 0;
    size_t from = 0, to = len;
    if (len > DIAG_LINE_MAX) {
        from = caret > DIAG_LINE_MAX / 2 ? caret - DIAG_LINE_MAX / 2 : 0;
        to = from + DIAG_LINE_MAX < len ? from + DIAG_LINE_MAX : len;
        if (to == len && len > DIAG_LINE_MAX)
            from = len - DIAG_LINE_MAX;
    }
    const char *pre = from > 0 ? "..." : "", *post = to < len ? "..." : "";
    fprintf(out, "    %s%.*s%s\n    %s", pre, (int)(to - from), line + from, post,
            from > 0 ? "   " : "");
    for (size_t i = from; i < caret && i < to; i++)
        fputc(line[i] == '\t' ? '\t' : ' ', out);
    fputc('^', out);
    for (size_t i = caret + 1; i < caret + (size_t)m->len && i < to; i++)
        fputc('~', out);
    fputc('\n', out);
}

void diag_print(const DiagCtx *d, FILE *out)
{
    for (int i = 0; i < d->n; i++)
        diag_print_one(d, &d->items[i], out, true);
    if (d->errors > d->limit)
        fprintf(out, "sdfc: too many errors (%d); stopped reporting after %d\n",
                d->errors, d->limit);
}

void errbuf_printf(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || errlen == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

static int edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > 63 || lb > 63)
        return 99;
    int row[64], prev[64], prev2[64];
    for (size_t j = 0; j < 64; j++)
        row[j] = prev[j] = prev2[j] = (int)j;
    for (size_t i = 1; i <= la; i++) {
        memcpy(prev2, prev, sizeof prev);
        memcpy(prev, row, sizeof row);
        int diag = row[0];
        row[0] = (int)i;
        for (size_t j = 1; j <= lb; j++) {
            int up = row[j];
            int best = diag + (a[i - 1] != b[j - 1]);
            if (row[j - 1] + 1 < best)
                best = row[j - 1] + 1;
            if (up + 1 < best)
                best = up + 1;
            /* a swap of two neighbours is one edit */
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && prev2[j - 2] + 1 < best)
                best = prev2[j - 2] + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[lb];
}

const char *diag_nearest(const char *name, const char *const *candidates, int n)
{
    const char *best = NULL;
    int best_d = 99;
    int limit = strlen(name) <= 3 ? 1 : strlen(name) <= 6 ? 2 : 3;
    for (int i = 0; i < n; i++) {
        int dist = edit_distance(name, candidates[i]);
        if (dist < best_d || (dist == best_d && best && strcmp(candidates[i], best) < 0)) {
            best_d = dist;
            best = candidates[i];
        }
    }
    return best_d <= limit ? best : NULL;
}
