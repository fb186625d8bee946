#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The installed package as another project meets it: `cmake --install` of BUILD_DIR into a
# temporary prefix, then examples/ configured and built outside the tree against it
# (find_package(ddpd)), once with plain -O2 and once with -O2 -march=native, and once more
# through pkg-config; each example run. The library's ABI must not depend on the consumer's ISA
# flags (a plain -O2 consumer of a -march=native library crashed inside Solver::Solve before
# Eigen's alignment was pinned). Also: every installed header compiles on its own, and a consumer
# that overrides the pinned alignment is refused at compile time, not at run time.
# Usage: check_package.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(realpath "$1") source=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
ok() { echo "ok:   $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; exit 1; }
prefix=$tmp/prefix
libdir=$(dirname "$(find "$prefix" -name libddpd_core.a | head -1)")
[[ -f $libdir/libddpd_config.a ]] && ok "installed libddpd_core.a and libddpd_config.a in ${libdir#"$prefix/"}" ||
  fail "libraries not installed"
for f in bin/ddpd include/ddpd/ddpd.hpp include/ddpd/version.hpp include/ddpd/config/load_problem.hpp \
         "${libdir#"$prefix/"}/cmake/ddpd/ddpdConfig.cmake" "${libdir#"$prefix/"}/cmake/ddpd/ddpdConfigVersion.cmake" \
         "${libdir#"$prefix/"}/pkgconfig/ddpd.pc"; do
  [[ -e $prefix/$f ]] && ok "installed $f" || fail "not installed: $f"
done
[[ -z $(find "$prefix/include" -name '*.cpp') ]] && ok "no sources among the installed headers" ||
  fail "sources installed under include/"

# J of the paper CSTR from the executable, for the in-process loader to match.
"$prefix/bin/ddpd" solve "$source/configs/cstr_paper.yaml" -q -o "$tmp/cli" --format json
cli_j=$(python3 -c 'import json,sys; print(repr(json.load(open(sys.argv[1]))["summary"]["final_cost"]))' "$tmp/cli/result.json")

for flags in "-O2" "-O2 -march=native"; do
  dir=$tmp/examples-${flags// /}
  if cmake -S "$source/examples" -B "$dir" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE= \
       "-DCMAKE_CXX_FLAGS=$flags" >"$dir.log" 2>&1 && cmake --build "$dir" -j 2 >>"$dir.log" 2>&1; then
    ok "examples built against the package with $flags"
  else
    cat "$dir.log"; fail "examples did not build with $flags"; continue
  fi
  if out=$("$dir/embed_solver" 2>&1) && grep -q converged <<<"$out"; then
    ok "embed_solver ($flags): $(head -2 <<<"$out" | tr '\n' ' ')"
  else
    fail "embed_solver ($flags) exit $?: $out"
  fi
  if out=$(cd "$source" && "$dir/load_and_solve" configs/cstr_paper.yaml 2>&1); then
    j=$(sed -n 's/.*J = //p' <<<"$out")
    # The library computes the solve; the consumer's own instantiations of Eigen's inline
    # templates may replace some of the library's at link time, which can move the last bits.
    # 1e-12 relative is far below any difference a wrong solve would make (the paper's J is 2.6).
    if python3 -c 'import sys; a, b = map(float, sys.argv[1:]); sys.exit(abs(a - b) > 1e-12 * abs(b))' "$j" "$cli_j"; then
      ok "load_and_solve ($flags): J = $j, ddpd solve $cli_j"
    else
      fail "load_and_solve ($flags): J = $j against ddpd solve's $cli_j"
    fi
  else
    fail "load_and_solve ($flags): $out"
  fi
  if out=$(cd "$source" && "$dir/load_and_solve" configs/cstr_paper.yaml solver.methd=ddp 2>&1); then
    fail "load_and_solve accepted a mistyped key"
  elif [[ $out == *"solver.methd"* ]]; then
    ok "load_and_solve ($flags) reports a mistyped key: $(head -1 <<<"$out")"
  else
    fail "load_and_solve's error does not name the key: $out"
  fi
done

export PKG_CONFIG_PATH=$libdir/pkgconfig
if g++ -std=c++17 -O2 "$source/examples/embed_solver.cpp" -o "$tmp/embed_pc" $(pkg-config --cflags --libs ddpd) \
     2>"$tmp/pc.log" && "$tmp/embed_pc" | grep -q converged; then
  ok "embed_solver through pkg-config (plain -O2) converged"
else
  cat "$tmp/pc.log"; fail "embed_solver through pkg-config"
fi
cflags=$(pkg-config --cflags ddpd)
bad=0
while IFS= read -r header; do
  echo "#include \"${header#"$prefix/include/"}\"" >"$tmp/one.cpp"
  g++ -std=c++17 -fsyntax-only $cflags "$tmp/one.cpp" 2>>"$tmp/headers.log" || { bad=1; echo "  $header"; }
done < <(find "$prefix/include" -name '*.hpp' | sort)
((bad == 0)) && ok "every installed header compiles on its own" || { cat "$tmp/headers.log"; fail "installed headers that do not compile alone"; }
if g++ -std=c++17 -fsyntax-only -I"$prefix/include" $(pkg-config --cflags eigen3) -DEIGEN_MAX_ALIGN_BYTES=16 \
     "$source/examples/embed_solver.cpp" 2>"$tmp/align.log"; then
  fail "a consumer with EIGEN_MAX_ALIGN_BYTES=16 compiled"
elif grep -q "ddpd: define EIGEN_MAX_ALIGN_BYTES=64" "$tmp/align.log"; then
  ok "a consumer with another Eigen alignment is refused at compile time"
else
  cat "$tmp/align.log"; fail "the alignment mismatch was not reported by ddpd's check"
fi

((failures == 0)) && echo "check_package.sh: every check held" || echo "check_package.sh: $failures checks failed"
((failures == 0))
