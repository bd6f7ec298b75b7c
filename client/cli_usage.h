// The `stylemotion` CLI's --help text: its commands and the style schedule's
// syntax (style_schedule.h has the rules).
#ifndef STYLEMOTION_CLIENT_CLI_USAGE_H_
#define STYLEMOTION_CLIENT_CLI_USAGE_H_

namespace stylemotion::client {

inline constexpr char kUsage[] =
    "streams motion from a stylemotion-server.\n"
    "\n"
    "  stylemotion models [--server=127.0.0.1:50051]\n"
    "  stylemotion stream --model=default_hfcrbm --style march=1 \\\n"
    "      --at 5s march=0.5,quickwalk=0.5 --at 10s quickwalk=1 --duration=15s "
    "\\\n"
    "      [--fast] [--mode=multipath|label] [--record=out.bvh] [--seed=N] \\\n"
    "      [--gibbs=N] [--raw_motion | --hold_planted_feet] \\\n"
    "      [--coordinates=native|unity|unreal] [--go_to='x,z;x,z[;stop]'] \\\n"
    "      [--at 8s stop --at 12s start]\n"
    "  stylemotion vmc --to=127.0.0.1:39539 --style march=1 [stream's flags]\n"
    "      (the stream sent on as VMC: OSC over UDP, Unity humanoid bones)\n"
    "  stylemotion bake --model=default_hfcrbm --style march=1 [--at ...] \\\n"
    "      --duration=10s --out=clip.bvh|--gltf=clip.glb [--bake_timeout=5m]\n"
    "\n"
    "Style schedule: --style NAME=W[,NAME=W...] gives the starting weights; "
    "each\n"
    "--at T WEIGHTS switches at T (e.g. 5s, 500ms, 1m30s) and --at T+R WEIGHTS "
    "ramps\n"
    "linearly over R. Keys go in increasing time order. The times are frame "
    "times,\n"
    "applied exactly and alike in both: from the first frame at or after T "
    "(a stream\n"
    "sends each key up to 1 s ahead as StyleUpdate.at_frame; a bake schedules "
    "it).\n"
    "Exit codes: 0 success (and --help), 1 server or file error, 2 bad "
    "arguments, 130 a stream aborted by a second Ctrl-C.";

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_CLI_USAGE_H_
