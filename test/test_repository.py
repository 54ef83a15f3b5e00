#!/usr/bin/python3
"""Tests that the repository stands alone: no file points outside it (at a
working library beside it, or /work/...), and every relative link of every
Markdown file resolves to a file or folder of the repository (with its
#anchor, where it names a heading of a Markdown file). Plain unittest
(catkin_add_nosetests runs it) over the files git tracks."""
import os
import re
import subprocess
import unittest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Paths that lead out of the repository into our working library.
# (Spelled in parts, so that this file names no such path itself.)
LIBRARY = "sha" + "red"
OUTSIDE = re.compile(r"\.\./%s\b|/work/%s\b|\b%s/(reference|seed|bench|DESIGN)|(?<![\w/])DESIGN\.md"
                     r"|(?<![\w/.])(reference|seed)/[\w.-]+\.(md|tex)\b"
                     % (LIBRARY, LIBRARY, LIBRARY))
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^\s*(```|~~~)")


def tracked_files():
    out = subprocess.run(["git", "-C", REPO, "ls-files", "-z"], stdout=subprocess.PIPE, check=True).stdout
    return [f for f in out.decode().split("\0") if f and os.path.isfile(os.path.join(REPO, f))]


def text_of(path):
    with open(os.path.join(REPO, path), "rb") as f:
        data = f.read()
    if b"\0" in data[:8192]:
        return None  # binary (a figure, a bag)
    return data.decode("utf-8", errors="replace")


def anchors_of(markdown):
    """GitHub's anchors of a Markdown text's headings."""
    out = set()
    for line in markdown.splitlines():
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
            out.add(slug)
    return out


def links_of(markdown):
    """(line number, target) of the links outside code blocks and code spans."""
    in_fence = False
    for n, line in enumerate(markdown.splitlines(), 1):
        if FENCE.match(line):
            in_fence = not in_fence
            continue
        if in_fence:
            continue
        for m in LINK.finditer(re.sub(r"`[^`]*`", "", line)):
            yield n, m.group(1)


class RepositoryTest(unittest.TestCase):
    def test_no_file_points_outside_the_repository(self):
        found = []
        for path in tracked_files():
            text = text_of(path)
            if text is None:
                continue
            for n, line in enumerate(text.splitlines(), 1):
                if OUTSIDE.search(line):
                    found.append("%s:%d: %s" % (path, n, line.strip()[:120]))
        self.assertEqual(found, [], "references outside the repository:\n" + "\n".join(found))

    def test_every_relative_markdown_link_resolves(self):
        broken = []
        for path in tracked_files():
            if not path.endswith(".md"):
                continue
            text = text_of(path)
            for n, target in links_of(text):
                if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("//"):
                    continue  # http:, https:, mailto:
                file_part, _, anchor = target.partition("#")
                resolved = os.path.normpath(os.path.join(REPO, os.path.dirname(path), file_part)) if file_part \
                    else os.path.join(REPO, path)
                if not resolved.startswith(REPO + os.sep) and resolved != REPO:
                    broken.append("%s:%d: %s leaves the repository" % (path, n, target))
                elif not os.path.exists(resolved):
                    broken.append("%s:%d: %s does not exist" % (path, n, target))
                elif anchor and resolved.endswith(".md") and anchor not in anchors_of(text_of(os.path.relpath(resolved, REPO))):
                    broken.append("%s:%d: %s: no heading #%s" % (path, n, target, anchor))
        self.assertEqual(broken, [], "broken links:\n" + "\n".join(broken))

    def test_the_checks_find_what_they_look_for(self):
        # The patterns themselves: a reference outside and a broken link are found.
        self.assertTrue(OUTSIDE.search("see ../%s/reference/tasks.md" % LIBRARY))
        self.assertTrue(OUTSIDE.search("/work/%s/reference/gym-v2-models" % LIBRARY))
        # The library's files named without it (a dangling pointer all the same).
        self.assertTrue(OUTSIDE.search("the paper's definition (%s/anchors.md)" % "reference"))
        self.assertTrue(OUTSIDE.search("Algorithm 1 of %s/opac-paper.tex" % "seed"))
        self.assertFalse(OUTSIDE.search("docs/reference.md and test/data/reach.yaml"))
        self.assertTrue(OUTSIDE.search("as %s.md defines it" % "DESIGN"))
        self.assertFalse(OUTSIDE.search("as docs/design.md defines it"))
        self.assertFalse(OUTSIDE.search("std::shared_ptr<Buffer> and a shared filesystem"))
        self.assertEqual(list(links_of("[a](docs/x.md) `[b](no.md)`\n```\n[c](d.md)\n```\n![e](f.png)")),
                         [(1, "docs/x.md"), (5, "f.png")])
        self.assertEqual(anchors_of("## Building by hand\n# The `opac_agent` node"),
                         {"building-by-hand", "the-opac_agent-node"})


if __name__ == "__main__":
    unittest.main()
