"""The LCM side of uwmp's Python tools, in one place: the lcm package (the
pinned venv, `make venv`), the uwmp types generated from lcm_types/ into
build/lcmgen/python (`make lcm-python`), and the default LCM URL.

    lcm, types = uwmp_lcm.load("mock_controller")
    msg = types.plan_request_t()

A missing piece ends the program with a line saying which `make` target
provides it."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"


def load(tool):
    """(the lcm module, the generated uwmp package) for the program named tool."""
    sys.path.insert(0, os.path.join(ROOT, "build", "lcmgen", "python"))
    try:
        import lcm
    except ImportError:
        sys.exit(f"{tool}: the Python lcm package is missing: run `make venv` and use build/venv/bin/python")
    try:
        import uwmp
        uwmp.trajectory_t  # the package imports every generated type
    except (ImportError, AttributeError):
        sys.exit(f"{tool}: the generated uwmp types are missing: run `make lcm-python`")
    return lcm, uwmp
