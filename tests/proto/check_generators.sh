#!/usr/bin/env bash
# The protocol must work with other languages' standard generators: protoc's Python and
# C# back ends, and @grpc/proto-loader for Node (installed from the npm registry into the
# build tree on first use).
set -euo pipefail
proto_dir="$1"
work="$2"
rm -rf "$work/out" && mkdir -p "$work/out/python" "$work/out/csharp"
protoc -I "$proto_dir" --python_out="$work/out/python" --csharp_out="$work/out/csharp" \
  stylemotion/v1/animation.proto
test -s "$work/out/python/stylemotion/v1/animation_pb2.py"
test -s "$work/out/csharp/Animation.cs"
# Debian's interpreter, which python3-protobuf serves (a pyenv python may shadow it).
/usr/bin/python3 -c "
import sys
sys.path.insert(0, '$work/out/python')
from stylemotion.v1 import animation_pb2 as pb
service = pb.DESCRIPTOR.services_by_name['AnimationService']
names = sorted(m.name for m in service.methods)
assert names == ['Bake', 'DescribeModel', 'ListModels', 'Session'], names
frame = pb.Frame(index=3, joint_rotations=[pb.Quat(w=1)])
assert pb.Frame.FromString(frame.SerializeToString()).index == 3
print('python: ' + ','.join(names))
"

if [ ! -d "$work/node/node_modules/@grpc/proto-loader" ]; then
  npm install --silent --no-audit --no-fund --prefix "$work/node" @grpc/proto-loader@0.7 >/dev/null
fi
NODE_PATH="$work/node/node_modules" node -e "
const loader = require('@grpc/proto-loader');
const def = loader.loadSync('stylemotion/v1/animation.proto', {includeDirs: ['$proto_dir']});
const service = def['stylemotion.v1.AnimationService'];
const methods = Object.keys(service).sort().join(',');
if (methods !== 'Bake,DescribeModel,ListModels,Session') { console.error('methods: ' + methods); process.exit(1); }
if (!service.Session.requestStream || !service.Session.responseStream) { console.error('Session is not bidi'); process.exit(1); }
console.log('proto-loader: ' + methods);
"
echo "1 passed, 0 failed"
