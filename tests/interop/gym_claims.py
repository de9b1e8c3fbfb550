"""Envs that find their own lander: N `gym.make` against one `lander sim --landers N` each
claim a lander of their own and fly it; one more is refused clearly (LanderTaken, naming the
holders) and leaves nothing claimed; `close()` gives a lander back; an explicit namespace
claims that lander or is refused naming its holder; and a crashed env's lander (its process
SIGKILLed, its DDS lease 2 s by a Fast DDS profile) is free again."""
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import gymnasium as gym

import lander_gym
from util import report

N = int(sys.argv[1])
out = {}


def make(**kwargs):
    # Generous: on a loaded machine a new participant can take seconds to discover the sim.
    return gym.make("lander/LunarLander-v3", timeout=20.0, **kwargs)


def namespace(env):
    return env.unwrapped._lander.namespace


started = time.monotonic()
envs = [make() for _ in range(N)]
out["made_seconds"] = time.monotonic() - started
out["namespaces"] = [namespace(e) for e in envs]
for e in envs:
    e.reset(seed=1)
out["all_fly"] = all(e.step(2)[4]["step"] == 1 for e in envs)

started = time.monotonic()
try:
    make()
    out["extra"] = None
except lander_gym.LanderTaken as e:
    out["extra"] = {"message": str(e), "seconds": time.monotonic() - started}

try:
    make(namespace=out["namespaces"][1])
    out["explicit_taken"] = None
except lander_gym.LanderTaken as e:
    out["explicit_taken"] = str(e)

envs[0].close()
again = make()
out["after_close"] = namespace(again)
again.close()

# A process that claims a lander and dies without a word.
profile = pathlib.Path(tempfile.mkdtemp()) / "short_lease.xml"
profile.write_text("""<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com"><profiles>
  <participant profile_name="short_lease" is_default_profile="true"><rtps><builtin><discovery_config>
    <leaseDuration><sec>2</sec><nanosec>0</nanosec></leaseDuration>
    <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
  </discovery_config></builtin></rtps></participant>
</profiles></dds>
""")
child_env = dict(os.environ, FASTDDS_DEFAULT_PROFILES_FILE=str(profile), FASTRTPS_DEFAULT_PROFILES_FILE=str(profile))
child = subprocess.Popen(
    [sys.executable, "-c",
     "import gymnasium as gym, lander_gym, time\n"
     "e = gym.make('lander/LunarLander-v3', timeout=20.0)\n"
     "e.reset(seed=2); e.step(0)\n"
     "print(e.unwrapped._lander.namespace, flush=True)\n"
     "time.sleep(600)\n"],
    stdout=subprocess.PIPE, text=True, env=child_env)
out["crashed_claimed"] = child.stdout.readline().strip()
child.kill()
child.wait()
killed = time.monotonic()
freed = None
while time.monotonic() - killed < 60:
    try:
        e = make()
        freed = {"namespace": namespace(e), "seconds": time.monotonic() - killed}
        e.close()
        break
    except lander_gym.LanderTaken:
        time.sleep(0.5)
out["crashed_freed"] = freed
for e in envs[1:]:
    e.close()
report(out)
