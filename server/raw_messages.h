// Parsing and serialising the service's messages by hand. Every method of
// AnimationService is raw (ByteBuffer in and out) because gRPC's typed callback
// API hides a request that does not parse: a unary call is answered
// UNIMPLEMENTED with an empty message, as if the method did not exist, and a
// failed stream read looks like a half-close. The wire format is the proto's.
#ifndef STYLEMOTION_SERVER_RAW_MESSAGES_H_
#define STYLEMOTION_SERVER_RAW_MESSAGES_H_

#include <google/protobuf/message.h>
#include <grpcpp/support/byte_buffer.h>
#include <grpcpp/support/server_callback.h>

#include "absl/status/status.h"

namespace stylemotion::server {

// Parses `bytes` into `message` (cleared first). INVALID_ARGUMENT naming the
// message type when they do not parse.
absl::Status ParseMessage(const grpc::ByteBuffer& bytes,
                          google::protobuf::Message* message);

// Serialises `message` into `bytes` (cleared first). INTERNAL on failure (only
// a message over protobuf's 2 GB limit fails).
absl::Status SerializeMessage(const google::protobuf::Message& message,
                              grpc::ByteBuffer* bytes);

// Ends a raw unary call: with `response` in `response_bytes` when `status` is
// OK, else with `status` (ToGrpcStatus).
void FinishUnary(grpc::ServerUnaryReactor* reactor, const absl::Status& status,
                 const google::protobuf::Message& response,
                 grpc::ByteBuffer* response_bytes);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_RAW_MESSAGES_H_
