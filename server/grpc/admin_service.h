// The ModelAdmin gRPC service: LoadCheckpoint (checks the bearer token and
// the checkpoint directory policy, then adds the file as a model's next
// version: into the model repository when there is one, else straight into
// the registry) and GetModelInfo. Synchronous API: a load takes seconds and
// runs on one of the admin server's own threads, never on the serving path.
//
// Who may call it: gRPC, on the admin server only. Thread-safe; concurrent
// loads are serialised by the registry.
#ifndef MUGL_SERVER_GRPC_ADMIN_SERVICE_H_
#define MUGL_SERVER_GRPC_ADMIN_SERVICE_H_

#include <grpcpp/grpcpp.h>

#include <string>

#include "mugl/v1/admin.grpc.pb.h"
#include "server/security/bearer_token.h"
#include "server/core/call_admission.h"
#include "server/ops/metrics.h"
#include "server/models/model_registry.h"
#include "server/models/repository_watcher.h"

namespace mugl::server {

struct AdminDependencies {
  ModelRegistry* registry = nullptr;
  CallAdmission* admission = nullptr;  // refuses loads while draining
  ServerMetrics* metrics = nullptr;    // may be null
  std::string admin_token;             // empty: no token required
  std::string checkpoint_dir;          // empty: any path may be loaded
  // The model repository's watcher; null or without a root: LoadCheckpoint
  // loads into the registry directly (a repository of one).
  RepositoryWatcher* watcher = nullptr;
};

class AdminService final : public v1::ModelAdmin::Service {
 public:
  explicit AdminService(AdminDependencies deps);

  grpc::Status LoadCheckpoint(grpc::ServerContext* context,
                              const v1::LoadCheckpointRequest* request,
                              v1::ModelInfo* response) override;
  grpc::Status GetModelInfo(grpc::ServerContext* context,
                            const v1::GetModelInfoRequest* request,
                            v1::ModelInfo* response) override;

 private:
  absl::Status Authenticate(const grpc::ServerContext& context) const;
  absl::Status DoLoad(const grpc::ServerContext& context,
                      const v1::LoadCheckpointRequest& request,
                      v1::ModelInfo* response);
  // Writes `path` into the repository as the next version of `model` (empty:
  // the default model), polls, and returns the version once available.
  absl::StatusOr<std::shared_ptr<const LoadedModel>> AddToRepository(
      const std::string& model, const std::string& path);
  grpc::Status Done(absl::string_view method, absl::Time started,
                    const absl::Status& status) const;

  const AdminDependencies deps_;
  const BearerTokenCheck token_check_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_GRPC_ADMIN_SERVICE_H_
