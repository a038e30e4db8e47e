"""``python -m threedmf.editor [FILE]``: start the editor."""
import sys

from .app import main

sys.exit(main(sys.argv[1:]))
