import sys

from strider.cli import main

sys.exit(main())
