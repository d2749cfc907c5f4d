"""``python -m morph_app``: the command line.

Guarded so that a spawned worker process, which imports the parent's ``__main__`` module
under another name, does not run the command again.
"""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
