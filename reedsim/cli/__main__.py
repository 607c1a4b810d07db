"""``python -m reedsim.cli``: the ``reedsim`` command."""

import sys

from reedsim.cli import main

sys.exit(main())
