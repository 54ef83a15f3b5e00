#!/usr/bin/python3
"""Tests of scripts/count_test_results.py, the line CI ends with: it counts
passed and failed cases over gtest and rostest result files, counts a
MISSING- or unreadable file as failed, and prints each failure's message
under its case. Plain unittest (catkin_add_nosetests runs it)."""
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts",
                      "count_test_results.py")

GTEST = """<?xml version="1.0"?>
<testsuites><testsuite name="Suite" tests="3">
  <testcase name="Good" classname="Suite"/>
  <testcase name="Bad" classname="Suite"><failure message="case.cpp:12&#10;Value of: answered&#10;  Actual: true">detail</failure></testcase>
  <testcase name="Skipped" classname="Suite" status="notrun"/>
</testsuite></testsuites>
"""


class CountTestResults(unittest.TestCase):
    def run_script(self, files):
        with tempfile.TemporaryDirectory() as top:
            for name, text in files.items():
                os.makedirs(os.path.dirname(os.path.join(top, name)) or top, exist_ok=True)
                with open(os.path.join(top, name), "w") as f:
                    f.write(text)
            p = subprocess.run([sys.executable, SCRIPT, top], stdout=subprocess.PIPE, universal_newlines=True)
            return p.returncode, p.stdout.splitlines()

    def test_counts_cases_and_shows_the_failure_message(self):
        code, lines = self.run_script({"opac/gtest-a.xml": GTEST})
        self.assertEqual(code, 1)
        self.assertEqual(lines[-1], "1 passed, 1 failed")
        self.assertEqual(lines[0], "FAILED: Suite.Bad (opac/gtest-a.xml)")
        self.assertIn("    case.cpp:12", lines)
        self.assertIn("      Actual: true", lines)

    def test_all_passed_exits_zero(self):
        good = GTEST.replace('<testcase name="Bad"', '<testcase name="Bad2"').split("<failure")[0] + "</testcase></testsuite></testsuites>"
        code, lines = self.run_script({"a.xml": good})
        self.assertEqual((code, lines[-1]), (0, "2 passed, 0 failed"))

    def test_missing_and_unreadable_files_count_as_failed(self):
        code, lines = self.run_script({"MISSING-x.xml": '<testsuite tests="1" failures="1"/>', "b.xml": "<not xml"})
        self.assertEqual(code, 1)
        self.assertEqual(lines[-1], "0 passed, 2 failed")

    def test_long_messages_are_cut(self):
        long = GTEST.replace("detail", "\n".join("line %d" % i for i in range(20)))
        _, lines = self.run_script({"a.xml": long})
        self.assertTrue(any(l.strip().startswith("... (") for l in lines), lines)


if __name__ == "__main__":
    unittest.main()
