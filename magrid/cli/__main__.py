import sys

from magrid.cli.app import main

sys.exit(main())
