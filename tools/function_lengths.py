#!/usr/bin/env python3
"""The longest Rust functions under a directory, in lines from `fn` to its
closing brace (rustfmt layout): python3 tools/function_lengths.py DIR [N]."""
import os
import re
import sys

FN = re.compile(r'^(\s*)(pub(\(crate\)|\(super\))? )?(async )?fn (\w+)')


def lengths(root):
    for folder, _, files in os.walk(root):
        for f in files:
            if not f.endswith('.rs'):
                continue
            path = os.path.join(folder, f)
            lines = open(path).read().split('\n')
            for i, line in enumerate(lines):
                m = FN.match(line)
                if not m or line.rstrip().endswith(';'):
                    continue
                indent = m.group(1)
                for j in range(i + 1, len(lines)):
                    if lines[j] == indent + '}':
                        yield j - i + 1, path, m.group(5), i + 1
                        break


if __name__ == '__main__':
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    for length, path, name, line in sorted(lengths(sys.argv[1]), reverse=True)[:n]:
        print(f'{length:5} {path}:{line} {name}')
