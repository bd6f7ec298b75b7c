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

// Every call of a client made with `token` carries "authorization: Bearer TOKEN"
// (a server with --auth_tokens_file); as metadata, since gRPC refuses call
// credentials on plaintext channels.
function bearerInterceptor(token) {
  return (options, nextCall) => new grpc.InterceptingCall(nextCall(options), {
    start(metadata, listener, next) {
      metadata.set('authorization', `Bearer ${token}`);
      next(metadata, listener);
    },
  });
}

function makeClient(address, token = '') {
  const definition = protoLoader.loadSync('stylemotion/v1/animation.proto', LOAD_OPTIONS);
  const pkg = grpc.loadPackageDefinition(definition).stylemotion.v1;
  const options = token ? { interceptors: [bearerInterceptor(token)] } : {};
  return new pkg.AnimationService(address, grpc.credentials.createInsecure(), options);
}

// "CODE_NAME: details" for a gRPC error, as the C++ CLI prints it.
function describeError(error) {
  const name = Object.keys(grpc.status).find((k) => grpc.status[k] === error.code);
  return `${name || error.code}: ${error.details || error.message}`;
}

module.exports = { makeClient, describeError, grpcStatus: grpc.status };
