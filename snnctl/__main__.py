import sys

from snnctl.cli import main

sys.exit(main())
