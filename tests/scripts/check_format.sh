#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Every C++ source of the project is formatted as .clang-format says (clang-format 14, Debian
# 12's; scripts/setup.sh installs it). Prints the files that are not and the command that
# fixes them. Usage: check_format.sh SOURCE_DIR
set -euo pipefail
cd "$1"
format=$(command -v clang-format-14 || command -v clang-format || true)
[[ -n $format ]] || { echo "check_format.sh: clang-format not found (Debian: clang-format)"; exit 1; }
mapfile -t files < <(find src include apps tests examples -name '*.cpp' -o -name '*.hpp' | sort)
bad=()
for f in "${files[@]}"; do
  "$format" --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if ((${#bad[@]})); then
  printf 'not formatted: %s\n' "${bad[@]}"
  echo "check_format.sh: ${#bad[@]} of ${#files[@]} files; fix with: $format -i FILE..."
  exit 1
fi
echo "check_format.sh: all ${#files[@]} C++ files formatted ($("$format" --version))"
