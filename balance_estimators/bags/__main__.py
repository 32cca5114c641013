"""``python -m balance_estimators.bags BAG...``: the offline analysis (``balance-analyze``)."""

import sys

from balance_estimators.bags.analyze import main

sys.exit(main())
