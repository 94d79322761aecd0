import sys

from percscore.cli.main import main

sys.exit(main())
