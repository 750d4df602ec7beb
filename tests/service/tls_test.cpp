// TLS and mutual TLS with certificates made by openssl for this test.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "service_fixture.h"

namespace wq::test {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A CA, a server certificate for localhost/127.0.0.1 and a client
// certificate, all signed by the CA; and a second CA the server never trusts.
class Tls : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("wavequad-tls-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    const std::string d = dir_->string();
    const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    std::string script =
        "set -e; cd '" + d + "';"
        "openssl req -x509" + key + " -keyout ca.key -out ca.pem -days 2 -subj '/CN=wavequad test CA';"
        "openssl req -x509" + key + " -keyout other_ca.key -out other_ca.pem -days 2 -subj '/CN=other CA';"
        "printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n' > san.ext;"
        "openssl req" + key + " -keyout server.key -out server.csr -subj '/CN=localhost';"
        "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 2 -extfile san.ext;"
        "openssl req" + key + " -keyout client.key -out client.csr -subj '/CN=wavequad client';"
        "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 2;"
        "openssl req" + key + " -keyout rogue.key -out rogue.csr -subj '/CN=rogue client';"
        "openssl x509 -req -in rogue.csr -CA other_ca.pem -CAkey other_ca.key -CAcreateserial -out rogue.pem -days 2";
    ok_ = std::system(("bash -c \"" + script + "\" > '" + d + "/openssl.log' 2>&1").c_str()) == 0;
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
  }
  void SetUp() override { ASSERT_TRUE(ok_) << "openssl failed: " << slurp(*dir_ / "openssl.log"); }

  static std::string file(const std::string& name) { return (*dir_ / name).string(); }

  std::unique_ptr<server::RemesherServer> start(bool mutual) {
    auto o = loopback_options();
    o.workers = 0;
    o.tls_cert = file("server.pem");
    o.tls_key = file("server.key");
    if (mutual) o.tls_client_ca = file("ca.pem");
    auto s = std::make_unique<server::RemesherServer>(o);
    s->start();
    return s;
  }

  // ListJobs over a TLS channel with the given client certificate (or none).
  grpc::Status call(int port, const std::string& client_cert, const std::string& client_key,
                    const std::string& ca = "ca.pem") {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = slurp(*dir_ / ca);
    if (!client_cert.empty()) {
      ssl.pem_cert_chain = slurp(*dir_ / client_cert);
      ssl.pem_private_key = slurp(*dir_ / client_key);
    }
    grpc::ChannelArguments args;
    args.SetSslTargetNameOverride("localhost");
    auto ch = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port), grpc::SslCredentials(ssl), args);
    auto stub = v1::Remesher::NewStub(ch);
    v1::ListJobsResponse resp;
    auto ctx = context(10);
    return stub->ListJobs(ctx.get(), v1::ListJobsRequest(), &resp);
  }

  static fs::path* dir_;
  static bool ok_;
};
fs::path* Tls::dir_ = nullptr;
bool Tls::ok_ = false;

TEST_F(Tls, ServerTlsAcceptsVerifyingClients) {
  auto s = start(false);
  auto st = call(s->port(), "", "");
  EXPECT_TRUE(st.ok()) << st.error_message();
  // A client that trusts another CA refuses the server.
  EXPECT_EQ(call(s->port(), "", "", "other_ca.pem").error_code(), grpc::StatusCode::UNAVAILABLE);
  // A plaintext client gets nowhere.
  auto plain = v1::Remesher::NewStub(
      grpc::CreateChannel("127.0.0.1:" + std::to_string(s->port()), grpc::InsecureChannelCredentials()));
  v1::ListJobsResponse resp;
  auto ctx = context(5);
  EXPECT_EQ(plain->ListJobs(ctx.get(), v1::ListJobsRequest(), &resp).error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(Tls, MutualTlsRefusesClientsWithoutACertificateItTrusts) {
  auto s = start(true);
  auto st = call(s->port(), "client.pem", "client.key");
  EXPECT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(call(s->port(), "", "").error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(call(s->port(), "rogue.pem", "rogue.key").error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(Tls, UnreadableCertificateFailsToStart) {
  auto o = loopback_options();
  o.workers = 0;
  o.tls_cert = file("missing.pem");
  o.tls_key = file("server.key");
  server::RemesherServer s(o);
  EXPECT_THROW(s.start(), std::runtime_error);
}

}  // namespace
}  // namespace wq::test
