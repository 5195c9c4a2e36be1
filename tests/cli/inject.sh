#!/bin/sh
# inject.sh MEMC WORKDIR -- the generated C is safe for any spec (issue 8,
# item 1): specs whose path, doc strings and units carry "*/", "/*", "\",
# a backslash-newline, newlines, "??/" trigraphs and "%n" must compile
# (no "-Werror=comment", no "a bug in memc"), must not run foreign code,
# and must show the texts unchanged (they reach the C only as escaped
# string literals; comments get a whitelisted copy).
memc=$1 dir=$2
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
bad=0
say() { echo "FAIL: $*"; bad=1; }
nl='
'
spec() { # spec FILE: a minimal spec with hostile doc strings and units
  cat >"$1" <<'SPEC'
# comment with */ and /* and \ and ??/ and %n%n%s
problem hostile "doc */ int x; /* ??/ \ %n%s"
indep t
param p = 1 [*/ ??/ %n] "*/ puts(0); /* \ ??/ ??= %n"
state y [m */]
phase only: t in [0, 1] nodes 4
y' = -p*y
at only.start: y = 1
guess y = 1 - t/2
output yend [?? */] "end value */ %n" = y(only.end)
SPEC
}
inj='int puts(const char*);__attribute__((constructor)) static void f(void){puts("INJECTED");}'
i=0
for d in \
  "a*\\${nl}/${nl}${inj}${nl}/*" \
  "b*??/${nl}/${nl}${inj}${nl}/*" \
  "c/*x" \
  "d*/x" \
  "e\\" \
  "f%n%s%n" \
  "g??/" \
  "h${nl}x"; do
  i=$((i + 1))
  mkdir -p "$d" || { say "mkdir $i"; continue; }
  spec "$d/x.mem"
  if ! "$memc" "$d/x.mem" -o "prog$i" >memc$i.out 2>&1; then
    say "path $i: memc failed: $(cat memc$i.out)"
    continue
  fi
  ./prog$i --no-h5 -q >run$i.out 2>&1 || say "path $i: program failed"
  grep -qx INJECTED run$i.out && say "path $i: foreign code ran"
  ./prog$i --help >help$i.out 2>&1
  grep -qx INJECTED help$i.out && say "path $i: foreign code ran (--help)"
  grep -qF '*/ puts(0); /* \ ??/ ??= %n' help$i.out ||
    say "path $i: doc string not shown verbatim"
  grep -qF '[*/ ??/ %n]' help$i.out || say "path $i: unit not shown verbatim"
  first=$(printf '%s' "$d" | head -n 1)
  grep -qF "(from $first" help$i.out || say "path $i: spec path not shown"
done
# a NUL byte in the spec is refused (it would cut /spec/source short)
printf 'problem z\n# a \000 b\n' >nul.mem
"$memc" nul.mem -o nulprog >nul.out 2>&1 && say "NUL byte accepted"
grep -q "NUL byte" nul.out || say "NUL byte: no clear message: $(cat nul.out)"
[ $bad = 0 ] && echo "inject: ok"
exit $bad
