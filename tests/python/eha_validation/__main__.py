"""``python -m eha_validation``: the same as the ``eha-validation`` command."""

import sys

from .cli import main

sys.exit(main())
