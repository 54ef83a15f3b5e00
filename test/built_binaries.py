"""The package's executables as built in the workspace, for the Python tests."""
from catkin.find_in_workspaces import find_in_workspaces


def binary(name):
    """The path of executable `name` of package opac (an AssertionError if it was not built)."""
    found = find_in_workspaces(["libexec"], project="opac", path=name, first_match_only=True)
    if not found:
        raise AssertionError("%s was not built" % name)
    return found[0]
