#pragma once
// Between the service contract (effort.v1 messages) and the framework's types, with every field
// of a request checked on the way in; and effort::Error codes as gRPC status codes.
#include <grpcpp/grpcpp.h>

#include "effort/v1/motion.pb.h"
#include "framework/core/error.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_request.h"
#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// The request as the framework's validator takes it (ranges are checked there).
EffortRequest request_from_proto(const v1::GenerateRequest& r);
/// The message a client sends for `q`: a region given twice is merged as the validator applies
/// targets (absolute values per metric; a scale replaces what came before), and a mix one target
/// cannot hold is an Error; resolving the message gives what resolving q gives, up to float precision.
v1::GenerateRequest request_to_proto(const EffortRequest& q);
/// Joints of a Motion: the skeleton's joints, frames * joints * 3 finite positions, frames within
/// [2, max_frames] at its own rate and at kEffortFps; `fps` gets its rate (0 = kEffortFps).
/// Errors name `field` (the message's field that holds the motion).
Joints joints_from_proto(const v1::Motion& m, const SkeletonDef& skeleton, int max_frames, double* fps,
                         const std::string& field = "motion");
void joints_to_proto(const Joints& j, double fps, v1::Motion* m);
/// `asked` (optional) says how each requested metric was asked for.
void effort_to_proto(const EffortTable& t, google::protobuf::RepeatedPtrField<v1::RegionEffort>* out,
                     const AskedTable& asked = {});
/// With `asked`, how each metric was asked for (kOverall where the message does not say).
EffortTable effort_from_proto(const google::protobuf::RepeatedPtrField<v1::RegionEffort>& in,
                              AskedTable* asked = nullptr);
/// An HTTP body as `msg` (proto3 JSON); an empty body, bad JSON or a misspelt field is an Error
/// naming `what`.
void message_from_json(const std::string& json, google::protobuf::Message* msg, const std::string& what);
grpc::StatusCode status_code_of(ErrorCode code);
ErrorCode error_code_of(grpc::StatusCode code);

}  // namespace effort
