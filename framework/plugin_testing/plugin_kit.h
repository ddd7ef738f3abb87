#pragma once
// The conformance kit: the contract every plugin of a kind must keep, checked on any registered
// plugin, in-tree or from a plugin library. For the model's layers (kinds "conditioning" and
// "denoiser") each check builds the plugin on a small config and asks one question (the
// autoencoders, kind "vae", have the same checks but padding, on features -> latents -> features,
// and one more, `linearisation`: linearise_decoder's output is decode's and its vector-Jacobian
// product is autograd's, vae_kit.cpp; the text encoders, kind "text", theirs on captions, with
// `unknown_words`: a word never fitted is named, text_kit.cpp; the evaluators, kind "evaluator",
// on motions and captions, evaluator_kit.cpp; the dataset readers, kind "dataset", on a folder
// named by an override: items, statistics, joints, repeatable, missing_root, dataset_kit.cpp):
//   schema       every field documented, the defaults validate, a bad value is an error naming it
//   shapes       the output has the input's shape over batch sizes and lengths
//   padding      padded frames and padded text tokens do not change the valid outputs
//   rows         a row's output does not depend on the other rows of its batch (so a batch split
//                over data-parallel ranks gives what one process does)
//   seed         two constructions under one torch seed are identical
//   gradients    every parameter gets a gradient from the output (but those the plugin declares
//                inert, SubLayer::inert_parameters, each with its reason)
//   save_load    saved and loaded into a fresh instance, the output is bit-identical
//   inference    the output under inference mode is the eval-mode output
//   data_parallel one step on 2 Gloo ranks, the batch split between them, gives every rank the
//                gradients of one process on the whole batch
// Used by tests (plugin_testing/gtest_kit.h) and by `effort plugins check`.
#include <string>
#include <vector>

namespace effort {

/// One promise a plugin broke: the check and what was seen.
struct ContractFailure {
  std::string check, message;
};

/// The kinds the kit checks.
std::vector<std::string> kit_kinds();

/// Runs every check on plugin `name` of `kind` (an Error if the kit does not know the kind or the
/// plugin is not registered), built from the kit's small config changed by `overrides`
/// ("text.weights=FILE": what a plugin needs that no default can give); empty when it keeps its
/// contract.
std::vector<ContractFailure> check_plugin_contract(const std::string& kind, const std::string& name,
                                                   const std::vector<std::string>& overrides = {});

/// "kind/name: check: message" lines, one per failure.
std::string describe(const std::string& kind, const std::string& name, const std::vector<ContractFailure>& failures);

}  // namespace effort
