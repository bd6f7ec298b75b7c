// Loads the StyleMotion protocol (proto/stylemotion/v1/animation.proto) with
// @grpc/proto-loader and makes an AnimationService client. Fields keep their proto
// names (root_position, joint_rotations), enums are their names as strings, and
// 64-bit integers are plain numbers, so messages go to the page as JSON unchanged.
'use strict';
const path = require('path');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');

const PROTO_DIR = path.resolve(__dirname, '..', '..', 'proto');
const LOAD_OPTIONS = {
  keepCase: true, longs: Number, enums: String, defaults: true, oneofs: true,
  includeDirs: [PROTO_DIR],
};

function makeClient(address) {
  const definition = protoLoader.loadSync('stylemotion/v1/animation.proto', LOAD_OPTIONS);
  const pkg = grpc.loadPackageDefinition(definition).stylemotion.v1;
  return new pkg.AnimationService(address, grpc.credentials.createInsecure());
}

// "CODE_NAME: details" for a gRPC error, as the C++ CLI prints it.
function describeError(error) {
  const name = Object.keys(grpc.status).find((k) => grpc.status[k] === error.code);
  return `${name || error.code}: ${error.details || error.message}`;
}

module.exports = { makeClient, describeError, grpcStatus: grpc.status };
