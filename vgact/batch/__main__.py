"""``python -m vgact.batch summary OUT [DEST]``: rescore a batch from its scenes' reports."""

import sys

from .report import main

sys.exit(main())
