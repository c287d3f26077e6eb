#!/usr/bin/python3
"""Prints the configuration key table of docs/configuration.md §5 from quadsim.list_keys():
one row per key, the six disturbance channels' keys as one row with <channel>, aliases
last. Usage: PYTHONPATH=build/python /usr/bin/python3 scripts/key_table.py > /tmp/keys.md
(then put it in place of the table; tests/python/test_config.py checks that the table
is this output, row for row)."""
import sys

CHANNELS = ["phi", "theta", "psi", "x", "y", "z"]


def main():
    try:
        import quadsim
    except ImportError as e:
        print(f"key_table: {e} (PYTHONPATH=build/python)", file=sys.stderr)
        return 2
    rows, seen = [], set()
    for k in quadsim.list_keys():
        parts = k.name.split(".")
        name = k.name
        if parts[0] == "disturbance" and parts[1] in CHANNELS + ["all"]:
            if parts[1] == "all":
                continue  # the <channel> row covers disturbance.all.*
            name = ".".join(["disturbance", "<channel>"] + parts[2:])
        if name in seen:
            continue
        seen.add(name)
        rows.append(f"| `{name}` | {k.type} | `{k.default}` | {k.doc.replace('the phi channel', 'the channel')} |")
    print("| key | type | default | meaning |\n|---|---|---|---|")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
