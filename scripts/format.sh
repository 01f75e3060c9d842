#!/usr/bin/env bash
# Formats every C++ source of the repository with its .clang-format (clang-format 14, Debian 12).
#   bash scripts/format.sh           rewrite the files in place
#   bash scripts/format.sh --check   change nothing; fail, listing the differences, when a file
#                                    is not formatted (what CI runs)
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/packages.sh
install_missing clang-format-14

mode=(-i)
if [ "${1:-}" = --check ]; then mode=(--dry-run -Werror); fi
# Tracked files and new ones git does not ignore; the version is pinned, since another formats
# differently.
git ls-files -z -co --exclude-standard '*.cpp' '*.h' '*.hpp' |
    xargs -0 clang-format-14 --style=file "${mode[@]}"
