#!/usr/bin/python3
"""Counts gtest and rostest cases in a catkin test_results directory.

usage: count_test_results.py TEST_RESULTS_DIR

Reads every JUnit XML file below the directory (gtest and rostest write one
per test binary or launch file; catkin writes MISSING-*.xml when a test
produced no result, which counts as a failure), prints one line per failed
case and, last, "N passed, M failed". Exits 1 if anything failed or nothing
ran.
"""
import os
import sys
import xml.etree.ElementTree as ET


def cases_of(path):
    """Yields (name, ok) for every test case in one result file."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        yield (os.path.basename(path) + " (unreadable: %s)" % e, False)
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
                yield (name, not failed)
    if not found:
        # A suite with failures/errors but no cases (for example a crashed binary).
        failures = int(root.get("failures", "0")) + int(root.get("errors", "0"))
        if failures or os.path.basename(path).startswith("MISSING-"):
            yield (os.path.basename(path), False)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    top = sys.argv[1]
    passed, failed = 0, 0
    for dirpath, _, files in os.walk(top):
        for f in sorted(files):
            if not f.endswith(".xml"):
                continue
            for name, ok in cases_of(os.path.join(dirpath, f)):
                if ok:
                    passed += 1
                else:
                    failed += 1
                    print("FAILED: %s" % name)
    print("%d passed, %d failed" % (passed, failed))
    sys.exit(0 if failed == 0 and passed > 0 else 1)


if __name__ == "__main__":
    main()
