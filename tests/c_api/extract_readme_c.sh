#!/bin/sh
# Writes the README's first ```c block (the C API example) to OUT; other C snippets are fenced ```C. Usage: extract_readme_c.sh README.md OUT
awk '/^```c$/ && !done { inside = 1; next } inside && /^```$/ { inside = 0; done = 1; next } inside' "$1" > "$2"
