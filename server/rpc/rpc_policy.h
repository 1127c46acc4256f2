// What every orthonet.v1.Recognizer RPC requires before its handler runs, declared once per RPC:
// the role its caller's token must have, whether it writes (refused on a read-only memory) and
// whether it needs the memory loaded (UNAVAILABLE while orthonetd is still loading).
// RecognizerServiceImpl::Serve applies them, in that order, around each handler.
#pragma once

#include "rpc/access_control.h"

namespace orthonet {

struct RpcPolicy {
  const char* method;  // as logged, counted in GetStats and named in errors
  Role role;
  bool writes;
  bool needs_memory;
};

namespace rpc {
inline constexpr RpcPolicy kRecognize{"Recognize", Role::kRecognize, false, true};
inline constexpr RpcPolicy kRecognizeScene{"RecognizeScene", Role::kRecognize, false, true};
inline constexpr RpcPolicy kTeach{"Teach", Role::kManage, true, true};
inline constexpr RpcPolicy kCorrect{"Correct", Role::kManage, true, true};
inline constexpr RpcPolicy kListCategories{"ListCategories", Role::kRecognize, false, true};
inline constexpr RpcPolicy kGetMemoryInfo{"GetMemoryInfo", Role::kRecognize, false, true};
inline constexpr RpcPolicy kGetCategory{"GetCategory", Role::kRecognize, false, true};
inline constexpr RpcPolicy kGetStreamFrame{"GetStreamFrame", Role::kRecognize, false, true};
inline constexpr RpcPolicy kGetViewImages{"GetViewImages", Role::kRecognize, false, true};
inline constexpr RpcPolicy kForgetCategory{"ForgetCategory", Role::kManage, true, true};
inline constexpr RpcPolicy kDeleteView{"DeleteView", Role::kManage, true, true};
inline constexpr RpcPolicy kRenameCategory{"RenameCategory", Role::kManage, true, true};
inline constexpr RpcPolicy kTrainClassifier{"TrainClassifier", Role::kManage, true, true};
inline constexpr RpcPolicy kGetClassifierInfo{"GetClassifierInfo", Role::kRecognize, false, true};
// A read-only memory can still be backed up.
inline constexpr RpcPolicy kBackup{"Backup", Role::kManage, false, true};
// Counters only: answers while the memory loads.
inline constexpr RpcPolicy kGetStats{"GetStats", Role::kRecognize, false, false};
}  // namespace rpc

}  // namespace orthonet
