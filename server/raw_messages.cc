#include "server/raw_messages.h"

#include <grpcpp/impl/codegen/proto_utils.h>

#include "absl/strings/str_cat.h"
#include "server/conversions.h"

namespace stylemotion::server {

namespace {
using Traits = grpc::SerializationTraits<google::protobuf::MessageLite>;
}  // namespace

absl::Status ParseMessage(const grpc::ByteBuffer& bytes,
                          google::protobuf::Message* message) {
  grpc::ByteBuffer copy(bytes);  // Deserialize consumes it; the copy is a ref
  if (!Traits::Deserialize(&copy, message).ok()) {
    message->Clear();
    return absl::InvalidArgumentError(
        absl::StrCat("request: the message does not parse as a ",
                     message->GetTypeName(), " (corrupt or truncated bytes)"));
  }
  return absl::OkStatus();
}

absl::Status SerializeMessage(const google::protobuf::Message& message,
                              grpc::ByteBuffer* bytes) {
  bytes->Clear();  // the writer needs an empty buffer
  bool own_buffer = false;
  const grpc::Status status = Traits::Serialize(message, bytes, &own_buffer);
  if (!status.ok()) {
    return absl::InternalError(absl::StrCat("the server could not serialize a ",
                                            message.GetTypeName(), ": ",
                                            status.error_message()));
  }
  return absl::OkStatus();
}

void FinishUnary(grpc::ServerUnaryReactor* reactor, const absl::Status& status,
                 const google::protobuf::Message& response,
                 grpc::ByteBuffer* response_bytes) {
  if (!status.ok()) {
    reactor->Finish(ToGrpcStatus(status));
    return;
  }
  reactor->Finish(ToGrpcStatus(SerializeMessage(response, response_bytes)));
}

}  // namespace stylemotion::server
