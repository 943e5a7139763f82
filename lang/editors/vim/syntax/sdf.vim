" Vim syntax file
" Language:    sdfc scene scripts (*.sdf), docs/language.md
" Install:     README.md, "Editors"
"
" The name lists between BEGIN and END are written by lang/editors/names.py
" from lang/lexer.re (keywords), src/sema.h (BUILTINS) and stdlib/*.sdf
" (fn and let names); edit that script, not the lists, and run it.
" tests/t_editors.sh fails when they are out of date.

if exists("b:current_syntax")
  finish
endif

syn case match

" A call of any other function; the builtins and stdlib names below are
" defined later, so they win where both match.
syn match   sdfFunctionCall "\<\h\w*\ze\s*("

" BEGIN names (lang/editors/names.py)
syn keyword sdfInclude import
syn keyword sdfKeyword let var fn sdf
syn keyword sdfConditional if else
syn keyword sdfRepeat for in break continue
syn keyword sdfStatement return
syn keyword sdfBoolean true false
syn keyword sdfType float int bool vec2 vec3 vec4 mat2 mat3 shape
syn keyword sdfBlock nextgroup=sdfBlockBody skipwhite skipnl camera light
      \ render scene
syn match   sdfBuiltin "\<\%(sin\|cos\|tan\|asin\|acos\|atan\|pow\|exp\)\ze\s*("
syn match   sdfBuiltin "\<\%(log\|exp2\|log2\|sqrt\|inversesqrt\|abs\|sign\|floor\)\ze\s*("
syn match   sdfBuiltin "\<\%(ceil\|fract\|round\|mod\|min\|max\|clamp\|mix\)\ze\s*("
syn match   sdfBuiltin "\<\%(step\|smoothstep\|length\|distance\|dot\|cross\|normalize\|reflect\)\ze\s*("
syn match   sdfBuiltin "\<\%(radians\|degrees\|transpose\|color\|material\|lipschitz\|exact\|bound\)\ze\s*("
syn match   sdfBuiltin "\<\%(preserve\|lip\|bounds_lo\|bounds_hi\|soft\|require\)\ze\s*("
syn keyword sdfBuiltinValue hard time
syn match   sdfStdlib "\<\%(segment_distance_2d\|segment_distance\|triangle_distance\|box_distance\|box_distance_2d\|extrude_distance\|trapezoid_distance\|smin\)\ze\s*("
syn match   sdfStdlib "\<\%(smax\|sphere\|box\|round_box\|box_frame\|torus\|capped_torus\|link\)\ze\s*("
syn match   sdfStdlib "\<\%(capsule\|cylinder\|rounded_cylinder\|cone\|capped_cone\|round_cone\|triangle\|cut_sphere\)\ze\s*("
syn match   sdfStdlib "\<\%(plane\|octahedron\|pyramid\|hex_prism\|tri_prism\|rhombus\|solid_angle\|ellipsoid\)\ze\s*("
syn match   sdfStdlib "\<\%(infinite_cylinder\|infinite_cone\|circle\|rectangle\|rounded_rectangle\|regular_polygon\|star\|arc\)\ze\s*("
syn match   sdfStdlib "\<\%(segment\|revolve\|extrude\|union\|intersect\|subtract\|smooth_union\|smooth_intersect\)\ze\s*("
syn match   sdfStdlib "\<\%(smooth_subtract\|xor\|chamfer_union\|chamfer_intersect\|round_union\|round_intersect\|morph\|complement\)\ze\s*("
syn match   sdfStdlib "\<\%(translate\|rotate\|rotate_x\|rotate_y\|rotate_z\|scale\|stretch\|onion\)\ze\s*("
syn match   sdfStdlib "\<\%(elongate\|mirror\|repeat\|repeat_polar\|twist\|bend\|displace\|lattice_hash\)\ze\s*("
syn match   sdfStdlib "\<\%(noise3\|noise2\|fbm3\|fbm2\|noise_bound\|noisy\|rough\|terrain\)\ze\s*("
syn keyword sdfStdlibConst PI NOISE3_LIPSCHITZ NOISE2_LIPSCHITZ HASH_STEP
" END names

" Operators (docs/language.md, sections 2 and 6); defined before the
" comments, so that // and /* start a comment, not an operator.
syn match   sdfOperator "[-+*/=<>!?|&]\|\.\.\|->"

" Comments: // to the end of the line, /* ... */ (not nested).
syn keyword sdfTodo TODO FIXME XXX NOTE contained
syn match   sdfComment "//.*$" contains=sdfTodo,@Spell
syn region  sdfComment start="/\*" end="\*/" contains=sdfTodo,@Spell

" Strings: only import paths.
syn region  sdfString start=+"+ skip=+\\.+ end=+"+ oneline

" Numbers (lang/lexer.re): 1 is an int; 1.5, .5, 1., 1e-3 are floats; in
" 0..4 the dots are the range operator.
syn match   sdfNumber "\<\d\+\>"
syn match   sdfFloat  "\<\d\+\.\%(\.\)\@!\d*\%([eE][+-]\=\d\+\)\="
syn match   sdfFloat  "\%(\.\)\@<!\.\d\+\%([eE][+-]\=\d\+\)\=\>"
syn match   sdfFloat  "\<\d\+[eE][+-]\=\d\+\>"

" A camera, light or render block: its fields are highlighted as such.
syn match   sdfField "\<\h\w*\ze\s*:" contained
syn region  sdfBlockBody matchgroup=sdfBrace start="{" end="}" contained
      \ contains=sdfField,sdfComment,sdfNumber,sdfFloat,sdfOperator,sdfBuiltin,
      \ sdfBuiltinValue,sdfStdlib,sdfStdlibConst,sdfBoolean,sdfType,sdfFunctionCall

hi def link sdfKeyword      Keyword
hi def link sdfConditional  Conditional
hi def link sdfRepeat       Repeat
hi def link sdfStatement    Statement
hi def link sdfInclude      Include
hi def link sdfBoolean      Boolean
hi def link sdfType         Type
hi def link sdfBlock        Structure
hi def link sdfBuiltin      Function
hi def link sdfBuiltinValue Constant
hi def link sdfStdlib       Function
hi def link sdfStdlibConst  Constant
hi def link sdfFunctionCall Function
hi def link sdfComment      Comment
hi def link sdfTodo         Todo
hi def link sdfString       String
hi def link sdfNumber       Number
hi def link sdfFloat        Float
hi def link sdfOperator     Operator
hi def link sdfField        Identifier
hi def link sdfBrace        Delimiter

let b:current_syntax = "sdf"
