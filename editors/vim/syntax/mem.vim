" Vim syntax file
" Language:    memc membrane-shape spec (.mem), docs/language.md
" Maintainer:  memc (editors/vim; tests/plot/test_editors.py checks the
"              word lists against compiler/lex.l, compiler/memc.h and compiler/lower.c)
" Install:     cp -r editors/vim/* ~/.vim/   (or ~/.config/nvim/)

if exists("b:current_syntax")
  finish
endif

syn case match

" keywords of the scanner (compiler/lex.l); `step` is also the built-in
" step(x, x0, g), highlighted as a function when a ( follows
syn keyword memStatement problem param unknown indep state let phase guess output
syn keyword memStatement sweep continue solver stage free fix at interface
syn keyword memClause    in length nodes cluster start end continuous except
syn keyword memClause    from to steps max_step max_points
" a keyword outranks every match in vim, so the clause `step` is a match,
" and the built-in step( a later (stronger) one
syn match   memClause    "\<step\>"
" solver options (compiler/check.c)
syn keyword memOption    rtol atol max_nodes scheme
" built-in functions (compiler/memc.h MEMC_FUNCS, lower.c) and the constant pi
syn keyword memFunction  sin cos tan exp log sqrt abs sinh cosh tanh asin acos atan asinh acosh atanh
syn keyword memFunction  atan2 pow min max window integral deriv
syn match   memFunction  "\<step\ze\s*("
syn keyword memConstant  pi

syn match   memComment   "#.*$" contains=memTodo,@Spell
syn keyword memTodo      contained TODO FIXME XXX NOTE
syn region  memString    start=+"+ end=+"+ oneline contains=@Spell
" a unit: a bracket with no comma inside, [pN/nm^2]
syn match   memUnit      "\[[^\],\[]*\]"
syn match   memNumber    "\<\d\+\(\.\d*\)\=\([eE][+-]\=\d\+\)\=\>"
syn match   memNumber    "\.\d\+\([eE][+-]\=\d\+\)\=\>"
" an ODE's left-hand side x' and a derivative c'
syn match   memDeriv     "\<\h\w*'"
" a phase end P.start / P.end
syn match   memPhaseEnd  "\<\h\w*\.\(start\|end\)\>"
syn match   memOperator  "[-+*/^=|:]"

hi def link memStatement Statement
hi def link memClause    Keyword
hi def link memOption    Identifier
hi def link memFunction  Function
hi def link memConstant  Constant
hi def link memComment   Comment
hi def link memTodo      Todo
hi def link memString    String
hi def link memUnit      Type
hi def link memNumber    Number
hi def link memDeriv     Special
hi def link memPhaseEnd  PreProc
hi def link memOperator  Operator

let b:current_syntax = "mem"
