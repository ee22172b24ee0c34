"""``python -m taichi_gcm.render RUN_DIR ...``: the same as ``taichi-gcm render RUN_DIR ...``,
with bad input reported on one line and exit code 2."""

import sys

from .cli import main
from .errors import RenderInputError

if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except RenderInputError as exc:
        print(f"taichi-gcm render: error: {exc}", file=sys.stderr)
        sys.exit(2)
