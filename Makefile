# sdfc: build, test, install.  See README.md.
#
#   make deps      install the Debian packages (and npm modules) it needs
#   make           build build/sdfc and its image plugin
#   make run       deps + build + render the default example
#   make test      deps + build + the whole test suite, then again under ASan + UBSan
#   make test-fast the suite once, quickly (no deps, no sanitizers)
#   make test-asan the suite on the ASan + UBSan build (build-asan/)
#   make demo      the paste-box page (docs/demo): its modules, a local server, the URL
#   make bench     timings (figures printed, never asserted)
#   make accuracy  docs/accuracy.md: every knob's cost and errors, measured
#   make docs      docs/images/tutorial/*.png, the pictures of docs/tutorial.md
#   make fuzz      the libFuzzer targets, built with clang under ASan + UBSan, in
#                  BUILD/fuzz/ (tests/fuzz/; how to run them: docs/reliability.md)
#   make install PREFIX=/usr/local DESTDIR=
#   make clean
#
# CFLAGS is yours (optimisation, sanitizers); the project's warnings and
# language flags are separate, so `make CFLAGS="-O1 -g -fsanitize=..."`
# keeps -Werror.  BUILD picks the output folder.

BUILD    ?= build
CC       ?= cc
CXX      ?= c++
CFLAGS   ?= -O2 -g
CXXFLAGS ?= -O2 -g
LDFLAGS  ?=
PREFIX   ?= /usr/local
DESTDIR  ?=

WARN     := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes
PROJ     := -std=c11 -D_GNU_SOURCE -ffp-contract=off -fno-math-errno -fno-trapping-math -MMD -MP \
            -Isrc -I$(BUILD)
LIBS     := -lm -lpthread -ldl -ledit $(shell pkg-config --libs libpng 2>/dev/null || echo -lpng16)

OIIO_CFLAGS := $(shell pkg-config --cflags OpenImageIO 2>/dev/null)
OIIO_LIBS   := $(shell pkg-config --libs OpenImageIO 2>/dev/null || echo -lOpenImageIO -lOpenImageIO_Util)

GEN_SRC  := $(BUILD)/gen/lexer.c $(BUILD)/gen/parser.c $(BUILD)/gen/stdlib_data.c \
            $(BUILD)/gen/tape_math_text.c
GEN_HDR  := $(BUILD)/gen/parser.h
SRC      := $(wildcard src/*.c)
OBJ      := $(SRC:src/%.c=$(BUILD)/obj/%.o) $(GEN_SRC:$(BUILD)/gen/%.c=$(BUILD)/obj/gen_%.o)
LIB_OBJ  := $(filter-out $(BUILD)/obj/main.o,$(OBJ))
UNIT_SRC := $(wildcard tests/unit/test_*.c)
UNIT_BIN := $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/%)
STDLIB   := $(sort $(wildcard stdlib/*.sdf))
VERSION  := 0.1.0

# make fuzz: clang with libFuzzer's coverage, ASan and UBSan, its own objects
# under BUILD/fuzz/obj (the generated sources are shared with the build).
# FUZZ_CFLAGS is yours, as CFLAGS is.
FUZZ_CC     ?= clang
FUZZ_CFLAGS ?= -O1 -g
FUZZ_SAN    := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer \
               -DSDFC_NO_CLONES
FUZZ_OBJ    := $(LIB_OBJ:$(BUILD)/obj/%=$(BUILD)/fuzz/obj/%)
FUZZ_SRC    := $(wildcard tests/fuzz/fuzz_*.c)
FUZZ_BIN    := $(FUZZ_SRC:tests/fuzz/%.c=$(BUILD)/fuzz/%)

.PHONY: all deps run test test-fast test-asan bench accuracy docs install clean unit fuzz demo
all: $(BUILD)/sdfc $(BUILD)/sdfc-image.so

$(BUILD)/sdfc: $(OBJ)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(OBJ) $(LIBS)

$(BUILD)/sdfc-image.so: src/image_oiio.cpp src/image.h
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -std=c++17 -Wall -Wextra -Werror -fPIC -shared -Isrc $(OIIO_CFLAGS) \
	    -o $@ src/image_oiio.cpp $(OIIO_LIBS)

# The interpreter's lane loops (src/tape_ops.inc) are vectorised by GCC;
# floor, ceil, fract and mod only under the dynamic cost model (-O3's) and
# -fno-trapping-math (in PROJ: sdfc never reads the floating-point
# exception flags, and no value changes).  docs/performance.md.
# (GCC's flag; a compiler without it, such as clang, vectorises by its own
# cost model.)
VECT_COST := $(shell $(CC) -fvect-cost-model=dynamic -E -x c /dev/null >/dev/null 2>&1 && \
                     echo -fvect-cost-model=dynamic)
$(BUILD)/obj/tape.o: PROJ += $(VECT_COST)
# The renderer's loops over rays (camera_view_rays, march_fast_steps) likewise.
$(BUILD)/obj/render.o: PROJ += $(VECT_COST)
# The machine code's helpers for sin, cos, atan and atan2 (src/mcode.c).
$(BUILD)/obj/mcode.o: PROJ += $(VECT_COST)

$(BUILD)/obj/%.o: src/%.c | $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(WARN) $(PROJ) -DSDFC_VERSION='"$(VERSION)"' -c -o $@ $<

# Generated code is compiled without -Wshadow etc. noise from the generators,
# but still with -Werror for everything they do not emit themselves.
$(BUILD)/obj/gen_%.o: $(BUILD)/gen/%.c | $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Wall -Wextra -Werror -Wno-unused-function -Wno-unused-parameter \
	    $(PROJ) -Ilang -c -o $@ $<

$(BUILD)/gen/lexer.c: lang/lexer.re | $(GEN_HDR)
	@mkdir -p $(dir $@)
	re2c -W --no-generation-date -o $@ $<

$(BUILD)/gen/parser.c $(BUILD)/gen/parser.h &: lang/parser.y
	@mkdir -p $(BUILD)/gen
	bison -Wall -Werror --defines=$(BUILD)/gen/parser.h -o $(BUILD)/gen/parser.c $<

$(BUILD)/gen/stdlib_data.c: $(STDLIB) lang/embed.sh
	@mkdir -p $(dir $@)
	sh lang/embed.sh $(STDLIB) > $@.tmp && mv $@.tmp $@

# The math functions' one source (src/tape_math.h), as the text jit.c
# writes into the native field's C.
$(BUILD)/gen/tape_math_text.c: src/tape_math.h lang/embed_text.sh
	@mkdir -p $(dir $@)
	sh lang/embed_text.sh jit_math_text jit.h src/tape_math.h > $@.tmp && mv $@.tmp $@

$(BUILD)/tests/%: tests/unit/%.c $(LIB_OBJ)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(WARN) $(PROJ) -Wno-missing-prototypes -o $@ $< $(LIB_OBJ) $(LIBS) -lcmocka

unit: $(UNIT_BIN)

fuzz: $(FUZZ_BIN)

$(BUILD)/fuzz/obj/%.o: src/%.c | $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_SAN) -fsanitize=fuzzer-no-link $(WARN) $(PROJ) \
	    -DSDFC_VERSION='"$(VERSION)"' -c -o $@ $<

# The generated lexer and parser are table code: comparisons traced for the
# fuzzer there cost a third of the time and teach it what sdf.dict says.
$(BUILD)/fuzz/obj/gen_%.o: $(BUILD)/gen/%.c | $(GEN_HDR)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_SAN) -fsanitize=fuzzer-no-link -fno-sanitize-coverage=trace-cmp \
	    -Wall -Wextra -Werror \
	    -Wno-unused-function -Wno-unused-parameter $(PROJ) -Ilang -c -o $@ $<

$(FUZZ_BIN): $(BUILD)/fuzz/%: tests/fuzz/%.c tests/fuzz/fuzz.h $(FUZZ_OBJ)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_SAN) -fsanitize=fuzzer $(WARN) $(PROJ) -o $@ $< \
	    $(FUZZ_OBJ) $(LIBS)

deps:
	@bash .ci/deps.sh

run: deps
	@$(MAKE) --no-print-directory all
	@$(BUILD)/sdfc examples/sphere.sdf -o $(BUILD)/sphere.png && \
	    echo "rendered examples/sphere.sdf to $(BUILD)/sphere.png"

# The whole suite (tests/run.sh), then the sanitizer build of it.  Like
# run, it installs what is missing first (a sub-make, so that pkg-config
# is asked again once the packages are there).
test: deps
	@$(MAKE) --no-print-directory all unit
	@bash tests/run.sh $(BUILD)
	@$(MAKE) --no-print-directory test-asan

test-fast: all unit
	@SDFC_FAST=1 bash tests/run.sh $(BUILD)

# The sanitizer build compiles one copy of the lane loops (SDFC_NO_CLONES,
# src/tape.h).
test-asan:
	@$(MAKE) --no-print-directory BUILD=build-asan \
	    CFLAGS="-O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -DSDFC_NO_CLONES" \
	    LDFLAGS="-fsanitize=address,undefined" all unit
	@SDFC_SANITIZE=1 ASAN_OPTIONS=detect_leaks=1 bash tests/run.sh build-asan

# The page loads three.js from docs/demo/node_modules and needs a server
# (browsers load no modules from file://).  DEMO_PORT picks the port.
DEMO_PORT ?= 8000
demo: all
	@if [ ! -d docs/demo/node_modules/three ]; then \
	    echo "npm ci in docs/demo"; (cd docs/demo && npm ci --no-audit --no-fund) || exit 1; fi
	@echo "the paste-box page: http://127.0.0.1:$(DEMO_PORT)/  (Ctrl-C stops the server)"
	@echo "paste the output of: $(BUILD)/sdfc --emit-glsl examples/sphere.sdf"
	@python3 -m http.server $(DEMO_PORT) --bind 127.0.0.1 --directory docs/demo

bench: all
	@bash tests/bench.sh $(BUILD)

accuracy: all
	@bash tests/accuracy.sh $(BUILD)

# The tutorial's pictures, from its scenes (examples/tutorial/); commit
# them.  tests/t_tutorial.sh checks that they are what this renders.
docs: all
	@bash tests/tutorial_images.sh $(BUILD)/sdfc docs/images/tutorial
	@echo "rendered docs/images/tutorial/*.png from examples/tutorial/*.sdf"

install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/lib/sdfc $(DESTDIR)$(PREFIX)/share/man/man1
	install -m 755 $(BUILD)/sdfc $(DESTDIR)$(PREFIX)/bin/sdfc
	install -m 755 $(BUILD)/sdfc-image.so $(DESTDIR)$(PREFIX)/lib/sdfc/sdfc-image.so
	if [ -f docs/sdfc.1 ]; then install -m 644 docs/sdfc.1 $(DESTDIR)$(PREFIX)/share/man/man1/sdfc.1; fi

clean:
	rm -rf build build-asan

-include $(OBJ:.o=.d) $(UNIT_BIN:=.d) $(FUZZ_OBJ:.o=.d) $(FUZZ_BIN:=.d)
