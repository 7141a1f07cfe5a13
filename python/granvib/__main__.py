"""`python3 -m granvib ...` (see granvib.cli)."""
import sys

from .cli import main

sys.exit(main())
