#!/usr/bin/python3
"""Counts gtest and rostest cases in a catkin test_results directory.

usage: count_test_results.py TEST_RESULTS_DIR

Reads every JUnit XML file below the directory (gtest and rostest write one
per test binary or launch file; catkin writes MISSING-*.xml when a test
produced no result, which counts as a failure), prints one line per failed
case with the first lines of its failure message (so that a log that keeps
only its tail still says which assertion broke) and, last, "N passed, M
failed". Exits 1 if anything failed or nothing ran.
"""
import os
import sys
import xml.etree.ElementTree as ET

# Lines of a failure's message printed under its case, each cut to a width.
MESSAGE_LINES = 6
MESSAGE_WIDTH = 200


def failure_text(case):
    """The message and text of a case's failure or error, "" if it passed."""
    parts = []
    for tag in ("failure", "error"):
        for node in case.findall(tag):
            parts.append(node.get("message") or "")
            parts.append(node.text or "")
    return "\n".join(p for p in parts if p.strip())


def summary_lines(text):
    """The first MESSAGE_LINES non-blank lines of text, each at most MESSAGE_WIDTH wide."""
    lines = [l.rstrip() for l in text.splitlines() if l.strip()]
    out = [l if len(l) <= MESSAGE_WIDTH else l[:MESSAGE_WIDTH] + "..." for l in lines[:MESSAGE_LINES]]
    if len(lines) > MESSAGE_LINES:
        out.append("... (%d more lines)" % (len(lines) - MESSAGE_LINES))
    return out


def cases_of(path):
    """Yields (name, ok, message) for every test case in one result file."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        yield (os.path.basename(path) + " (unreadable: %s)" % e, False, "")
        return
    suites = [root] if root.tag == "testsuite" else root.iter("testsuite")
    found = False
    for suite in suites:
        for case in suite.iter("testcase"):
            found = True
            name = "%s.%s" % (case.get("classname", suite.get("name", "?")), case.get("name", "?"))
            failed = case.find("failure") is not None or case.find("error") is not None
            skipped = case.find("skipped") is not None or case.get("status") == "notrun"
            if not skipped:
                yield (name, not failed, failure_text(case) if failed else "")
    if not found:
        # A suite with failures/errors but no cases (for example a crashed binary).
        failures = int(root.get("failures", "0")) + int(root.get("errors", "0"))
        if failures or os.path.basename(path).startswith("MISSING-"):
            yield (os.path.basename(path), False, "")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    top = sys.argv[1]
    passed, failed = 0, 0
    for dirpath, _, files in os.walk(top):
        for f in sorted(files):
            if not f.endswith(".xml"):
                continue
            path = os.path.join(dirpath, f)
            for name, ok, message in cases_of(path):
                if ok:
                    passed += 1
                else:
                    failed += 1
                    print("FAILED: %s (%s)" % (name, os.path.relpath(path, top)))
                    for line in summary_lines(message):
                        print("    " + line)
    print("%d passed, %d failed" % (passed, failed))
    sys.exit(0 if failed == 0 and passed > 0 else 1)


if __name__ == "__main__":
    main()
