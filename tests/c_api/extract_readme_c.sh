#!/bin/sh
# Writes the README's first ```c block to OUT. Usage: extract_readme_c.sh README.md OUT
sed -n '/^```c$/,/^```$/p' "$1" | sed '1d;$d' > "$2"
