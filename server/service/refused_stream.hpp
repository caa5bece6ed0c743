// A server stream that ends at once with a status: what a streaming RPC
// answers a caller it does not let in (UNAUTHENTICATED) before any reactor
// of its own exists. gRPC owns it; it deletes itself in OnDone.
#pragma once

#include <grpcpp/grpcpp.h>

namespace sonodem::service {

template <class Message>
class RefusedStream final : public grpc::ServerWriteReactor<Message> {
 public:
  static RefusedStream* start(const grpc::Status& status) {
    auto* reactor = new RefusedStream();
    reactor->Finish(status);
    return reactor;
  }
  void OnDone() override { delete this; }

 private:
  RefusedStream() = default;
};

}  // namespace sonodem::service
