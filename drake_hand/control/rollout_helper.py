"""A rollout helper process (started by `RolloutEngine` when controller.rollout_processes > 1):
`python -m drake_hand.control.rollout_helper FD`, FD its end of a socket pair."""

import sys
from multiprocessing.connection import Connection

from drake_hand.control.rollout import serve_helper

if __name__ == "__main__":
    serve_helper(Connection(int(sys.argv[1])))
