import sys

from tethernet_gym.cli import main

sys.exit(main())
