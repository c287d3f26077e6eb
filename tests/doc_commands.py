#!/usr/bin/env python3
"""Runs every command block of a Markdown document, in order, in a fresh folder, and
compares the output where the document shows it (docs/testing.md §2).

A block is a fenced code block; its info string says what it is:

  console   `$ COMMAND` lines (a line ending in a backslash continues the command); the
            lines after a command, up to the next `$ `, are its output as the document
            shows it. The command runs with bash; its stdout and stderr together must
            match that output (see "Matching" below): a command shown without output
            must print nothing, one that prints what the document leaves out shows `...`. A command must exit 0, unless the
            block is marked `exit=N` (```console exit=2), then every command of it must
            exit N. Both streams are read as one, in the order they were written.
  sh        commands run with bash as one script (`set -e`); output not compared.
  python    code run in the document's Python session (one namespace per document).
  pycon     an interactive session: `>>> ` and `... ` lines are run in that namespace, the
            lines after them are the printed value or output, matched as below.
  LANGUAGE file=NAME (```toml file=my_mission.toml)
            written to NAME in the folder, for the commands after it.
  anything else (text, toml without file=, cmake, ...): not run.

An HTML comment on the line before a fence, `<!-- doc-test: not run: REASON -->`, keeps
a console, sh, python or pycon block from running; the reason must say where what it
shows is tested instead. A command-like block that is indented instead of fenced is an
error, so that no command escapes the test.

Matching (line by line, after collapsing runs of blanks): a line `...` matches any
number of lines; `...` inside a line matches any text; a number matches a number that
agrees with it to the digits shown (within half a unit of its last digit: the document
says 0.786 for 0.78596...), so output is compared as far as the document states it.

The fresh folder holds links to the repository's top-level entries and `build` is a
link to the build folder under test; `results/` and every file the commands write are
the folder's own. Python finds the module through PYTHONPATH=build/python.

Usage: doc_commands.py --build BUILD_DIR [--repo REPO] [--keep] DOC.md
Exit code 0 when every block ran as the document says; 1 lists what did not.
"""
import argparse
import contextlib
import doctest
import io
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

RUN_LANGUAGES = {"console", "sh", "python", "pycon"}
NOT_RUN = re.compile(r"<!--\s*doc-test:\s*not run:\s*(\S.*?)\s*-->")
COMMAND_LIKE = re.compile(
    r"^\s*(\$ |>>> |build/bin/|bash |python3 |/usr/bin/python3 |mpirun |sbatch |cmake |ctest |scripts/|h5dump )")
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


class Block:
    def __init__(self, line, language, options, text, not_run):
        self.line = line
        self.language = language
        self.options = options
        self.text = text
        self.not_run = not_run


def blocks_of(text):
    """The fenced blocks of a document, and the errors of its indented command blocks."""
    lines = text.splitlines()
    blocks, errors = [], []
    i = 0
    in_list = False
    while i < len(lines):
        line = lines[i]
        fence = re.match(r"^(\s*)(```+)\s*([A-Za-z0-9_+-]*)\s*(.*)$", line)
        if fence:
            indent, ticks, language, rest = fence.groups()
            options = dict(re.findall(r"(\w+)=(\S+)", rest))
            start = i + 1
            body = []
            i += 1
            while i < len(lines) and not lines[i].strip().startswith(ticks):
                body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
                i += 1
            previous = lines[start - 2] if start >= 2 else ""
            marker = NOT_RUN.search(previous)
            if "doc-test" in previous and not marker:
                errors.append(f"line {start}: a doc-test comment needs 'not run: REASON'")
            blocks.append(Block(start, language, options, "\n".join(body) + "\n",
                                marker.group(1) if marker else None))
            i += 1
            continue
        if re.match(r"^\s*([-*+]|\d+\.)\s", line):
            in_list = True
        elif not line.strip():
            pass
        elif not line.startswith(" "):
            in_list = False
        indented_prompt = re.match(r"^ {4,}(\$ |>>> )", line)
        if ((line.startswith("    ") and not in_list and i > 0 and not lines[i - 1].strip()
             and COMMAND_LIKE.match(line)) or indented_prompt):
            errors.append(f"line {i + 1}: an indented command block; fence it (```console, ```sh, ```python)")
        i += 1
    return blocks, errors


def normalise(line):
    return " ".join(line.split())


def number_matches(expected, actual):
    try:
        a = float(actual)
        e = float(expected)
    except ValueError:
        return False
    mantissa = expected.lower().split("e")[0]
    exponent = int(expected.lower().split("e")[1]) if "e" in expected.lower() else 0
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    unit = 10.0 ** (exponent - decimals)
    return abs(a - e) <= 0.5 * unit * (1 + 1e-9)


def line_matches(expected, actual):
    """One expected line against one actual line: `...` is any text, numbers to the
    digits shown, everything else literally."""
    expected, actual = normalise(expected), normalise(actual)
    parts = re.split(r"(\.\.\.|" + NUMBER.pattern + r")", expected)
    pattern = ""
    numbers = []
    for part in parts:
        if not part:
            continue
        if part == "...":
            pattern += ".*?"
        elif NUMBER.fullmatch(part):
            pattern += "(" + NUMBER.pattern + ")"
            numbers.append(part)
        else:
            pattern += re.escape(part)
    m = re.fullmatch(pattern, actual)
    if not m:
        return False
    return all(number_matches(e, a) for e, a in zip(numbers, m.groups()))


def output_matches(expected_lines, actual_lines):
    """Whether the actual lines match the expected ones (`...` lines any number of lines)."""
    expected_lines = [l for l in expected_lines if l.strip()]
    actual_lines = [l for l in actual_lines if l.strip()]

    def match(i, j):
        if i == len(expected_lines):
            return j == len(actual_lines)
        if normalise(expected_lines[i]) == "...":
            return any(match(i + 1, k) for k in range(j, len(actual_lines) + 1))
        return j < len(actual_lines) and line_matches(expected_lines[i], actual_lines[j]) and match(i + 1, j + 1)

    return match(0, 0)


class DigitsChecker(doctest.OutputChecker):
    def check_output(self, want, got, optionflags):
        if super().check_output(want, got, optionflags | doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE):
            return True
        return output_matches(want.splitlines(), got.splitlines())


def console_commands(text):
    """(command, expected output lines) pairs of a console block."""
    commands = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("$ "):
            command = lines[i][2:]
            while command.endswith("\\") and i + 1 < len(lines):
                i += 1
                command = command + "\n" + lines[i]
            output = []
            i += 1
            while i < len(lines) and not lines[i].startswith("$ "):
                output.append(lines[i])
                i += 1
            commands.append((command, output))
        else:
            i += 1
    return commands


def fresh_folder(repo, build, where):
    folder = pathlib.Path(where)
    for entry in repo.iterdir():
        if entry.name in (".git", "results") or entry.name.startswith("build"):
            continue
        (folder / entry.name).symlink_to(entry)
    (folder / "build").symlink_to(build)
    return folder


def environment(folder, build):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(build / "python") + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["MPLBACKEND"] = "Agg"
    env.pop("TERM", None)
    env["COLUMNS"] = "100"
    return env


def run_document(doc, repo, build, keep):
    text = doc.read_text(encoding="utf-8")
    blocks, problems = blocks_of(text)
    work = tempfile.mkdtemp(prefix="quadsim-doc-")
    folder = fresh_folder(repo, build, work)
    env = environment(folder, build)
    namespace = {"__name__": "__doc__"}
    ran = skipped = 0
    old_cwd = os.getcwd()
    old_path = list(sys.path)
    sys.path.insert(0, str(build / "python"))
    os.chdir(folder)
    os.environ.update({k: env[k] for k in ("PYTHONPATH", "MPLBACKEND")})
    try:
        for block in blocks:
            where = f"{doc.name}:{block.line}"
            if "file" in block.options:
                path = folder / block.options["file"]
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(block.text, encoding="utf-8")
                continue
            if block.language not in RUN_LANGUAGES:
                continue
            if block.not_run:
                skipped += 1
                print(f"{where}: not run ({block.not_run})")
                continue
            ran += 1
            timeout = float(block.options.get("timeout", 300))
            if block.language == "console":
                want_code = int(block.options.get("exit", 0))
                for command, expected in console_commands(block.text):
                    try:
                        r = subprocess.run(["bash", "-c", command], cwd=folder, env=env, stdout=subprocess.PIPE,
                                           stderr=subprocess.STDOUT, text=True, timeout=timeout)
                    except subprocess.TimeoutExpired:
                        problems.append(f"{where}: `{command}` ran longer than {timeout:g} s")
                        continue
                    got = r.stdout.splitlines()
                    if r.returncode != want_code:
                        problems.append(f"{where}: `{command}` exited {r.returncode}, not {want_code}:\n"
                                        + "\n".join(got[-20:]))
                    elif not output_matches(expected, got):
                        problems.append(f"{where}: `{command}` printed\n" + "\n".join(got)
                                        + "\n-- where the document shows --\n" + "\n".join(expected))
                    print(f"{where}: $ {command.splitlines()[0]} -> {r.returncode}")
            elif block.language == "sh":
                try:
                    r = subprocess.run(["bash", "-e", "-c", block.text], cwd=folder, env=env, capture_output=True,
                                       text=True, timeout=timeout)
                except subprocess.TimeoutExpired:
                    problems.append(f"{where}: the sh block ran longer than {timeout:g} s")
                    continue
                print(f"{where}: sh -> {r.returncode}")
                if r.returncode != 0:
                    problems.append(f"{where}: the sh block exited {r.returncode}:\n" + (r.stdout + r.stderr)[-3000:])
            elif block.language == "python":
                out = io.StringIO()
                try:
                    with contextlib.redirect_stdout(out):
                        exec(compile(block.text, where, "exec"), namespace)
                    print(f"{where}: python ok")
                except BaseException as e:  # noqa: BLE001 - every failure is reported
                    problems.append(f"{where}: the python block raised {type(e).__name__}: {e}")
            elif block.language == "pycon":
                parser = doctest.DocTestParser()
                test = parser.get_doctest(block.text, namespace, where, str(doc), block.line)
                runner = doctest.DocTestRunner(checker=DigitsChecker(), optionflags=doctest.ELLIPSIS)
                report = io.StringIO()
                runner.run(test, out=report.write, clear_globs=False)
                namespace.update(test.globs)
                print(f"{where}: pycon {runner.failures} of {runner.tries} examples failed")
                if runner.failures:
                    problems.append(f"{where}: the session differs:\n" + report.getvalue())
    finally:
        os.chdir(old_cwd)
        sys.path[:] = old_path
        if keep:
            print(f"folder kept: {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    print(f"{doc.name}: {ran} blocks run, {skipped} not run, {len(problems)} problem(s)")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", required=True, type=pathlib.Path)
    parser.add_argument("--repo", type=pathlib.Path, default=pathlib.Path(__file__).resolve().parent.parent)
    parser.add_argument("--keep", action="store_true", help="keep the fresh folder")
    parser.add_argument("doc", type=pathlib.Path)
    args = parser.parse_args()
    problems = run_document(args.doc.resolve(), args.repo.resolve(), args.build.resolve(), args.keep)
    for p in problems:
        print("FAILED " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
