#!/usr/bin/env python3
"""Compares what each ```sh grpcurl block of a markdown file printed with the output the file
documents for it, so that a stale documented answer fails a test:

    documented_output.py FILE.md OUT_DIR

OUT_DIR holds LINE.txt for each block (LINE: the line of its opening fence), written by
readme_examples.sh. A block's documented output is the plain ``` (or ```json, ```text) block that
follows it with only blank lines between; a block without one is only run, not compared, and a
page where no block has one fails (nothing would be checked).

Both sides are normalised before they are compared line by line:
  - JSON field names in lowerCamelCase become the proto names ("viewId" -> "view_id"): grpcurl
    prints either, depending on its version and the server's descriptors;
  - values that differ from run to run are masked: recent-view ids (32 hex digits), times,
    latencies, byte counts, paths and folders, the calling client's address, thread counts;
  - a trailing comma is dropped (an abridged object ends where the answer goes on).
Integers must be equal (counts, stored view ids, memory versions); other numbers within 1% (the
CNN's floats may differ in their last digits from one CPU to another). In the documented output,
a line that starts with "..." stands for any number of lines (what the documentation abridges),
and "..." inside a line for any text.
Exit status 0 when every documented output matches, 1 otherwise (with both sides printed).
"""
import functools
import pathlib
import re
import sys

CAMEL_KEY = re.compile(r'"([a-z][a-zA-Z0-9]*)":')
MASKED_KEY = re.compile(r'(_at|seconds|_ms|_ms_.*|^latency.*|bytes|^client|path|_dir|threads)$')
KEY_VALUE = re.compile(r'^"([a-z0-9_]+)": (.*?)(,?)$')
RECENT_VIEW_ID = re.compile(r'"[0-9a-f]{32}"')
NUMBER = re.compile(r'-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?')


def snake(match):
    name = re.sub(r'([A-Z])', lambda m: '_' + m.group(1).lower(), match.group(1))
    return f'"{name}":'


def normalise(line):
    line = CAMEL_KEY.sub(snake, line.strip())
    line = RECENT_VIEW_ID.sub('"<recent view id>"', line)
    kv = KEY_VALUE.match(line)
    if kv and MASKED_KEY.search(kv.group(1)) and kv.group(2) not in ('{', '['):
        line = f'"{kv.group(1)}": <masked>'
    return line.rstrip(',')


def documented_outputs(markdown):
    """{fence line of a ```sh grpcurl block: its documented output lines}"""
    lines = markdown.splitlines()
    outputs = {}
    i = 0
    while i < len(lines):
        if re.fullmatch(r'```sh grpcurl\s*', lines[i]):
            start = i + 1
            i += 1
            while i < len(lines) and not re.fullmatch(r'\s*```\s*', lines[i]):
                i += 1
            j = i + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            # The output block: bare, or tagged with what it holds (json, text), not another command.
            if j < len(lines) and re.fullmatch(r'```(json|text)?\s*', lines[j]):
                k = j + 1
                while k < len(lines) and not re.fullmatch(r'```\s*', lines[k]):
                    k += 1
                outputs[start] = lines[j + 1:k]
                i = k
        i += 1
    return outputs


def line_pattern(documented):
    parts = [re.escape(p) for p in re.split(r'\s*\.\.\.\s*', documented)]
    return re.compile('.*'.join(parts) + r'\Z')


def numbers_agree(documented, actual):
    a_numbers, d_numbers = NUMBER.findall(actual), NUMBER.findall(documented)
    if len(a_numbers) != len(d_numbers):
        return False
    for d, a in zip(d_numbers, a_numbers):
        if re.fullmatch(r'-?\d+', d) and re.fullmatch(r'-?\d+', a):
            if d != a:
                return False
        elif abs(float(d) - float(a)) > 0.01 * max(abs(float(d)), abs(float(a))) + 1e-6:
            return False
    return True


def line_matches(documented, actual):
    if '...' in documented:
        return line_pattern(documented).match(actual) is not None
    return (NUMBER.sub('#', documented) == NUMBER.sub('#', actual)
            and numbers_agree(documented, actual))


def outputs_match(documented, actual):
    @functools.lru_cache(maxsize=None)
    def match(i, j):
        if i == len(documented):
            return j == len(actual)
        if documented[i].startswith('...'):
            return any(match(i + 1, k) for k in range(j, len(actual) + 1))
        return j < len(actual) and line_matches(documented[i], actual[j]) and match(i + 1, j + 1)

    return match(0, 0)


def main():
    if len(sys.argv) != 3:
        print(__doc__.splitlines()[3], file=sys.stderr)
        return 2
    markdown, out_dir = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    compared, failed = 0, 0
    for start, documented in sorted(documented_outputs(markdown.read_text()).items()):
        printed = out_dir / f'{start}.txt'
        if not printed.exists():
            print(f'FAIL {markdown.name} line {start}: the block did not run')
            failed += 1
            continue
        doc = [normalise(l) for l in documented if l.strip()]
        actual = [normalise(l) for l in printed.read_text().splitlines() if l.strip()]
        compared += 1
        if not outputs_match(doc, actual):
            failed += 1
            print(f'FAIL {markdown.name} line {start}: the output differs from the documented one')
            print('  documented (normalised):')
            print('\n'.join('    ' + l for l in doc))
            print('  printed (normalised):')
            print('\n'.join('    ' + l for l in actual))
    print(f'documented outputs of {markdown.name}: {compared - failed} of {compared} match')
    if compared == 0:
        print(f'FAIL {markdown.name}: no grpcurl block is followed by its documented output')
        return 1
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
