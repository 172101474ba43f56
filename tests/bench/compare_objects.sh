#!/usr/bin/env bash
# Which objects of two build trees hold the same machine code: a
# load-independent answer to "did this change make the hot path slower?"
# (docs/performance.md, "Same code, same speed"). For each static library
# both trees have (default: the kinematics and the renderer), each object's
# disassembly with relocations, addresses dropped, is compared; SAME means
# every instruction of every function is identical, so a benchmark
# difference between the trees in code of SAME objects is noise.
#   tests/bench/compare_objects.sh OLD_BUILD NEW_BUILD [libtars_x.a ...]
set -u
old=${1:?usage: compare_objects.sh OLD_BUILD NEW_BUILD [LIB.a ...]}
new=${2:?usage: compare_objects.sh OLD_BUILD NEW_BUILD [LIB.a ...]}
shift 2
libs=("$@")
[ ${#libs[@]} -gt 0 ] || libs=(libtars_kin.a libtars_render.a)
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT
dis() { objdump -dr --no-addresses --no-show-raw-insn -C "$1" | grep -v 'file format'; }
same=0 diff=0
for lib in "${libs[@]}"; do
    for side in old new; do
        tree=$old; [ "$side" = new ] && tree=$new
        [ -f "$tree/lib/$lib" ] || { echo "compare_objects: $tree/lib/$lib: no such library"; exit 2; }
        mkdir -p "$tmp/$side/$lib" && (cd "$tmp/$side/$lib" && ar x "$tree/lib/$lib")
    done
    for o in $(ls "$tmp/old/$lib"); do
        if [ ! -f "$tmp/new/$lib/$o" ]; then
            echo "GONE $lib $o"
            continue
        fi
        if cmp -s <(dis "$tmp/old/$lib/$o") <(dis "$tmp/new/$lib/$o"); then
            echo "SAME $lib $o"; same=$((same + 1))
        else
            n=$(diff <(dis "$tmp/old/$lib/$o") <(dis "$tmp/new/$lib/$o") | grep -c '^[<>]')
            echo "DIFF $lib $o ($n instruction lines differ)"; diff=$((diff + 1))
        fi
    done
done
echo "compare_objects: $same objects the same, $diff different"
