// TLS end to end: a test CA made here with the openssl command (a server
// certificate for localhost/127.0.0.1, a client certificate for mutual
// TLS), a real server with --tls-cert/--tls-key (and --tls-client-ca), and
// real clients: gRPC with the CA, a plain client that must fail, and the
// CLI with --tls-ca.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "service/server_process.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

const std::string kCli = SONODEM_CLI_BIN;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// ca.pem, server.pem/.key (SAN localhost, 127.0.0.1), client.pem/.key.
struct TestCa {
  TempDir dir{"sonodem-tls"};
  bool made = false;
  TestCa() {
    const std::string d = dir.path.string();
    const std::string key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const std::string script = fmt::format(
        "cd '{0}' && "
        "openssl req -x509 {1} -keyout ca.key -out ca.pem -days 2 -subj '/CN=sonodem test CA' && "
        "openssl req {1} -keyout server.key -out server.csr -subj '/CN=localhost' && "
        "printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\nextendedKeyUsage=serverAuth\\n' > server.ext && "
        "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 2 "
        "-extfile server.ext && "
        "openssl req {1} -keyout client.key -out client.csr -subj '/CN=alice' && "
        "printf 'extendedKeyUsage=clientAuth\\n' > client.ext && "
        "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 2 "
        "-extfile client.ext",
        d, key);
    std::string out;
    made = run_command("(" + script + ") 2>&1", &out) == 0;
    EXPECT_TRUE(made) << out;
  }
  std::string operator/(const std::string& name) const { return dir / name; }
};

std::shared_ptr<grpc::Channel> tls_channel(const ServerProcess& server, const TestCa& ca, bool with_client_cert) {
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = slurp(ca / "ca.pem");
  if (with_client_cert) {
    ssl.pem_cert_chain = slurp(ca / "client.pem");
    ssl.pem_private_key = slurp(ca / "client.key");
  }
  return grpc::CreateChannel(server.address(), grpc::SslCredentials(ssl));
}

grpc::Status list_jobs(const std::shared_ptr<grpc::Channel>& channel) {
  auto ctx = context_with_deadline(10s);
  v1::ListJobsResponse out;
  return v1::SimulationService::NewStub(channel)->ListJobs(ctx.get(), {}, &out);
}

TEST(Tls, ServerWithCertificateServesTlsClientsOnly) {
  TestCa ca;
  ASSERT_TRUE(ca.made);
  ServerProcess server({"--tls-cert", ca / "server.pem", "--tls-key", ca / "server.key"});

  const auto status = list_jobs(tls_channel(server, ca, false));
  EXPECT_TRUE(status.ok()) << status.error_message();
  // A plain-text client does not get through a TLS port.
  EXPECT_FALSE(list_jobs(server.channel()).ok());

  std::string out;
  ASSERT_EQ(run_command(kCli + " scene example single-bubble > " + ca / "scene.json"), 0);
  EXPECT_EQ(run_command(kCli + " --server " + server.address() + " --tls-ca " + ca / "ca.pem" + " submit " +
                            ca / "scene.json" + " 2>&1",
                        &out),
            0)
      << out;
  EXPECT_NE(out.find("job-000001"), std::string::npos) << out;
  // Without --tls-ca the CLI speaks plain text and is not understood.
  EXPECT_NE(run_command(kCli + " --server " + server.address() + " list 2>/dev/null"), 0);
}

TEST(Tls, MutualTlsRequiresAClientCertificateOfTheCa) {
  TestCa ca;
  ASSERT_TRUE(ca.made);
  ServerProcess server({"--tls-cert", ca / "server.pem", "--tls-key", ca / "server.key", "--tls-client-ca",
                        ca / "ca.pem"});
  EXPECT_FALSE(list_jobs(tls_channel(server, ca, false)).ok());
  const auto status = list_jobs(tls_channel(server, ca, true));
  EXPECT_TRUE(status.ok()) << status.error_message();

  std::string out;
  EXPECT_EQ(run_command(kCli + " --server " + server.address() + " --tls-ca " + ca / "ca.pem" + " --tls-cert " +
                            ca / "client.pem" + " --tls-key " + ca / "client.key" + " list 2>&1",
                        &out),
            0)
      << out;
  EXPECT_NE(run_command(kCli + " --server " + server.address() + " --tls-ca " + ca / "ca.pem" + " list 2>/dev/null"),
            0);
}

TEST(Tls, ExposedServerRefusesToStartWithoutTokensOrTls) {
  // 0.0.0.0 is not loopback: no tokens and no TLS is refused with the reason.
  TempDir dir{"sonodem-exposed"};
  std::string out;
  const std::string server = SONODEM_SERVER_BIN;
  EXPECT_EQ(run_command(server + " --listen 0.0.0.0:0 --data-dir " + dir / "data" + " 2>&1", &out), 1);
  EXPECT_NE(out.find("--auth-tokens"), std::string::npos) << out;
  EXPECT_NE(out.find("--insecure-no-auth"), std::string::npos) << out;
  // Tokens without TLS would cross the network in clear: refused too.
  std::ofstream(dir / "tokens") << "sha256:" << std::string(64, 'a') << " alice\n";
  EXPECT_EQ(run_command(server + " --listen 0.0.0.0:0 --data-dir " + dir / "data" + " --auth-tokens " + dir / "tokens" +
                            " 2>&1",
                        &out),
            1);
  EXPECT_NE(out.find("--tls-cert"), std::string::npos) << out;
  EXPECT_NE(out.find("--insecure-no-tls"), std::string::npos) << out;
}

}  // namespace
}  // namespace sonodem::test_support
