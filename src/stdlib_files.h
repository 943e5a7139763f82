/* stdlib_files.h: the standard library modules embedded in the binary.
 *
 * The modules are the files stdlib/NAME.sdf, turned into C strings at build
 * time (lang/embed.sh).  `core` is the prelude, loaded into every program;
 * the others are loaded by `import "NAME";`.
 */
#ifndef SDFC_STDLIB_FILES_H
#define SDFC_STDLIB_FILES_H

typedef struct StdlibFile {
    const char *name;   /* "core", "noise", ... */
    const char *text;
} StdlibFile;

extern const StdlibFile stdlib_files[];
extern const int stdlib_nfiles;

#define STDLIB_PRELUDE "core"

#endif
