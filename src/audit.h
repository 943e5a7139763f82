/* audit.h: are the declared Lipschitz bounds of a scene's fields true?
 *
 * The marcher steps by d / L, so a field whose gradient exceeds its
 * declared L oversteps and misses the surface.  scene_audit samples |grad|
 * of each node of the scene's tree (dual-number gradients of the node's
 * own tape, scene_shape_tape) at AUDIT_POINTS points of the scene's box and
 * compares it with the node's L.  One audit serves `--check` (a warning
 * at each user field that exceeds its bound, docs/cli.md) and the REPL's
 * `:audit` (a table of every node, docs/repl.md), so both suggest the
 * same `.lipschitz()` value for the same scene.
 */
#ifndef SDFC_AUDIT_H
#define SDFC_AUDIT_H

#include "scene.h"

enum { AUDIT_POINTS = 4096 };

typedef enum {
    AUDIT_WITHIN,           /* max |grad| <= 1.05 L */
    AUDIT_EXCEEDED,         /* above, and none of its parts is: declare .lipschitz(suggest) */
    AUDIT_INHERITED         /* above, as a part of it is */
} AuditVerdict;

typedef struct AuditRow {
    const Shape *shape;
    float worst;            /* the largest |grad| found */
    AuditVerdict verdict;
    double suggest;         /* AUDIT_EXCEEDED: 1.1 x worst, rounded up to two digits */
} AuditRow;

typedef struct Audit {
    AuditRow *rows;         /* kids before parents, as in Scene.shapes */
    int n;
    int exceeded;           /* rows with AUDIT_EXCEEDED */
} Audit;

/* Audits the nodes of s's tree: not those wrapped by lipschitz(),
 * exact() or bound() (the wrapper is audited), not color()/material()
 * nodes (their kid is).  user_only: only fields written in the user's
 * files, not the stdlib's (whose bounds are derived).  Computes the
 * scene's bounds when needed. */
Audit scene_audit(Scene *s, bool user_only);
void audit_free(Audit *a);

/* Whether sh is a field literal written in a user's file. */
bool audit_user_field(const Shape *sh);

#endif
