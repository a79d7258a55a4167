#!/usr/bin/env bash
# DualSPHysics 5.4 (CPU) as a peer: build it from a git snapshot of its
# public repository and run one of its examples as it ships.
#
#   tools/peers/dualsphysics.sh build GITDIR PREFIX
#       writes src/source and src/lib of GITDIR's HEAD out file by file (some
#       large blobs of the snapshot are absent, so `git archive` cannot),
#       builds the CPU solver into PREFIX/bin and adds GenCase v5.0.229 from
#       the repository's history (the newest snapshot lacks the Linux one).
#   tools/peers/dualsphysics.sh example GITDIR COMMIT PATH OUTDIR [DP] [TIMEMAX]
#       writes the example directory PATH of COMMIT into OUTDIR, sets the
#       spacing and the run time if given (nothing else; the <normals> of mDBC,
#       which DBC walls do not read and GenCase v5.0 refuses, are left out),
#       runs GenCase and the
#       solver on 2 threads with CSV particle output, and prints the wall time.
set -euo pipefail
cmd=${1:?usage: build GITDIR PREFIX | example GITDIR COMMIT PATH OUTDIR [DP] [TIMEMAX]}
case $cmd in
build)
    git_dir=$2 prefix=$(realpath -m "$3")
    mkdir -p "$prefix/src" "$prefix/bin"
    git -C "$git_dir" ls-tree -r HEAD --format='%(objectname) %(path)' |
        grep -E ' src/(source|lib)/' | while read -r blob path; do
            mkdir -p "$prefix/$(dirname "$path")"
            git -C "$git_dir" cat-file -p "$blob" >"$prefix/$path" 2>/dev/null ||
                { rm -f "$prefix/$path"; echo "absent in the snapshot: $path" >&2; }
        done
    mkdir -p "$prefix/bin/linux"
    (cd "$prefix/src/source" &&
        make -f Makefile_cpu -j"$(nproc)" COMPILE_CHRONO=NO COMPILE_MOORDYNPLUS=NO >"$prefix/build.log" 2>&1) ||
        { tail -30 "$prefix/build.log"; exit 1; }
    # GenCase v5.0.229 (commit 1dfd0cd): the 5.4 solver reads its output with DBC walls.
    git -C "$git_dir" cat-file -p 17bfaa7f7c11f172185ebd6fab6cb7c209a9cb6e >"$prefix/bin/linux/GenCase_linux64"
    chmod +x "$prefix/bin/linux/GenCase_linux64"
    git -C "$git_dir" cat-file -p HEAD:bin/linux/DsphConfig.xml >"$prefix/bin/linux/DsphConfig.xml"
    ls -l "$prefix/bin/linux"
    ;;
example)
    git_dir=$2 commit=$3 path=$4 out=$(realpath -m "$5") dp=${6:-} tmax=${7:-}
    bin=${DSPH_BIN:?set DSPH_BIN to PREFIX/bin/linux of the build}
    mkdir -p "$out"
    git -C "$git_dir" ls-tree "$commit" "$path/" --format='%(objectname) %(path)' | while read -r blob p; do
        git -C "$git_dir" cat-file -p "$blob" >"$out/$(basename "$p")"
    done
    def=$(cd "$out" && ls *_Def.xml | head -1)
    [ -n "${DEF:-}" ] && def=$DEF
    [ -n "$dp" ] && sed -i -E "s|(<definition dp=\")[^\"]*|\1$dp|" "$out/$def"
    [ -n "$tmax" ] && sed -i -E "s|(key=\"TimeMax\" value=\")[^\"]*|\1$tmax|" "$out/$def"
    # GenCase v5.0 does not read <normals> (mDBC's, unused with DBC walls).
    sed -i '/<normals /,/<\/normals>/d' "$out/$def"
    name=${def%_Def.xml}
    cd "$out"
    "$bin/GenCase_linux64" "${name}_Def" "run/$name" -save:all >gencase.log
    start=$(date +%s.%N)
    "$bin/DualSPHysics5.4CPU_linux64" "run/$name" run -cpu -ompthreads:2 -sv:csv -svres:1 >solver.log 2>&1 || true
    end=$(date +%s.%N)
    echo "wall time: $(echo "$end - $start" | bc) s"
    tail -5 solver.log
    ;;
*) echo "unknown command $cmd" >&2; exit 2 ;;
esac
