#!/usr/bin/env python3
"""The documentation runner must fail where a document and its commands disagree:
output that differs, output where the document shows none, a number beyond its stated digits, a wrong exit code, an indented
command block, a not-run marker without a reason; and pass a document that is right.

Usage: doc_commands_selftest.py BUILD_DIR
"""
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import doc_commands  # noqa: E402

GOOD = '''# good
```console
$ echo 0.78596 steps 79
0.786 steps 79
$ printf 'a\\nb\\nc\\n'
a
...
$ echo took 12.5 s
took ... s
```
```toml file=cfg/x.toml
a = 1
```
```sh
test -f cfg/x.toml
```
```console exit=3
$ exit 3
```
```python
x = 2 + 2
```
```pycon
>>> x * 0.1
0.4
>>> print(1 / 3)
0.333
```
<!-- doc-test: not run: too long; tests/x covers it -->
```console
$ false
```
'''

BAD = {
    "output differs": "```console\n$ echo 1 2\n1 3\n```\n",
    "output where none is shown": "```console\n$ echo something\n```\n",
    "number beyond its digits": "```console\n$ echo 0.78596\n0.785\n```\n",
    "exit code": "```console\n$ exit 1\n```\n",
    "indented command": "Text.\n\n    build/bin/simulate --help\n",
    "marker without reason": "<!-- doc-test: skip -->\n```console\n$ true\n```\n",
    "python raises": "```python\nraise ValueError('no')\n```\n",
    "pycon differs": "```pycon\n>>> 1 + 1\n3\n```\n",
}


def main():
    build = pathlib.Path(sys.argv[1]).resolve()
    repo = pathlib.Path(__file__).resolve().parent.parent
    failures = []
    with tempfile.TemporaryDirectory() as d:
        doc = pathlib.Path(d) / "good.md"
        doc.write_text(GOOD)
        problems = doc_commands.run_document(doc, repo, build, False)
        if problems:
            failures.append("a right document was rejected:\n" + "\n".join(problems))
        for name, text in BAD.items():
            doc = pathlib.Path(d) / "bad.md"
            doc.write_text(text)
            if not doc_commands.run_document(doc, repo, build, False):
                failures.append(f"{name}: accepted")
    checks = [("0.786", "0.78596", True), ("0.785", "0.78596", False), ("1e-5", "1.4e-5", True),
              ("1.2e-5", "1.4e-5", False), ("79", "79", True), ("79", "78", False), ("3", "3.4", True), ("3", "3.6", False)]
    for e, a, want in checks:
        if doc_commands.number_matches(e, a) != want:
            failures.append(f"number_matches({e}, {a}) is not {want}")
    for f in failures:
        print(f)
    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
