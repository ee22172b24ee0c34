"""``python -m taichi_gcm ...``: the same as the ``taichi-gcm`` command."""
import sys

from taichi_gcm.cli import main

if __name__ == "__main__":
    sys.exit(main())
